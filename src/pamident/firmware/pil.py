"""Processor in the loop: the firmware cycle-counted in simavr, and the seat co-simulated.

Two uses of the simavr harness (``firmware/pil/pil_harness.c``):

* :func:`run_vector` feeds a test vector of ADC codes (:func:`test_vector`) to the firmware
  and reads back, for every control step, the DAC codes it wrote over I²C and the CPU cycle
  of the timer tick and of each edge of its phase pins;
* :class:`SimavrController` keeps the harness running and answers one step at a time, so
  that :func:`cosimulate` can close the loop around the plant in Python with the firmware
  itself computing the valve commands.

:func:`cosimulate` is a Python version of the fixed-step loop of :mod:`pamident.seat.plant`
(same velocity-Verlet scheme, same tabulated muscle gains, same exact valve lag, same
controller instants) whose controller is any callable ``(adc_z, adc_v) -> (dac1, dac2)``:
the :class:`~pamident.firmware.twin.Twin`, the firmware in simavr, or
:class:`KernelController` (the simulator's own float64 controller, to check the loop).
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass, replace

import numpy as np

from pamident.errors import RunError, UsageError

from .build import F_CPU_HZ, FirmwareBuild

__all__ = ["TWI_HZ", "TWI_PERIODS_PER_DAC_WRITE", "DAC_WRITES_PER_STEP", "i2c_bus_cycles",
           "test_vector", "PILRun", "run_vector", "SimavrController", "KernelController",
           "cosimulate", "quiet_profile"]

#: TWI bit rate the firmware sets [Hz] (firmware/src/main.c).
TWI_HZ = 400_000
#: SCL periods of one DAC write: start, 3 bytes of 9 bits (8 data + acknowledge), stop.
TWI_PERIODS_PER_DAC_WRITE = 1 + 3 * 9 + 1
#: DAC writes per control step.
DAC_WRITES_PER_STEP = 2


def _linear_gain_table(muscle, zb: float, mounting=None):
    """The simulator's gain table (muscles as mounted on the seat), for the pressure-linear
    muscles the firmware supports."""
    from pamident.seat.plant import gain_table

    if not muscle.model.pressure_linear:
        raise UsageError(f"the firmware co-simulation supports muscle models linear in pressure "
                         f"(exponential, weibull, tondu_lopez, chou_hannaford), not "
                         f"{muscle.model.name!r} with its elastic term")
    return gain_table(muscle, zb, mounting=mounting)


def i2c_bus_cycles(f_cpu: float = F_CPU_HZ, twi_hz: float = TWI_HZ) -> int:
    """CPU cycles the two DAC writes keep the I²C bus busy, from the datasheet [cycles].

    SCL = F_CPU/(16 + 2·TWBR) with TWBR = (F_CPU/TWI_HZ − 16)/2 (prescaler 1), so one SCL
    period is 16 + 2·TWBR CPU cycles (40 at 16 MHz and 400 kHz). simavr 1.6 completes a TWI
    byte in a few cycles instead, so the bus time is added from here (docs/firmware.md).

    Parameters
    ----------
    f_cpu : float
        CPU clock [Hz].
    twi_hz : float
        SCL rate [Hz].
    """
    twbr = int((f_cpu / twi_hz - 16) // 2)
    return DAC_WRITES_PER_STEP * TWI_PERIODS_PER_DAC_WRITE * (16 + 2 * twbr)


def test_vector(steps: int = 2048, seed: int = 0):
    """ADC codes that cover the whole operating range, the saturation and the set level.

    Parameters
    ----------
    steps : int
        Number of steps (≥ 1000).
    seed : int
        Seed of the random part.

    Returns
    -------
    adc_z, adc_v : ndarray of int
        In order: the four corners of the code square (both muscles saturated in two of
        them), the set level (512, 512: z = 0 and v = 0 exactly, F* = 0), a sweep of the
        velocity code at z = 0 and of the displacement code at v = 0 (every code once when
        ``steps`` allows), then seeded uniform pairs, with the set level every 64 steps.
    """
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1000:
        raise UsageError(f"the test vector needs at least 1000 steps, got {steps!r}")
    rng = np.random.default_rng(seed)
    corners = [(0, 0), (0, 1023), (1023, 0), (1023, 1023), (512, 512)]
    n_sweep = min(1024, max(0, (steps - len(corners)) // 4))
    sweep = np.linspace(0, 1023, n_sweep).round().astype(int)
    z = [c[0] for c in corners] + [512] * n_sweep + list(sweep)
    v = [c[1] for c in corners] + list(sweep) + [512] * n_sweep
    rest = steps - len(z)
    rz = rng.integers(0, 1024, rest)
    rv = rng.integers(0, 1024, rest)
    rz[::64], rv[::64] = 512, 512
    return np.concatenate([z, rz]).astype(int), np.concatenate([v, rv]).astype(int)


@dataclass
class PILRun:
    """What the firmware did in simavr, one entry per control step.

    Parameters
    ----------
    variant : str
        ``expf`` or ``table``.
    adc_z, adc_v : ndarray
        The input codes.
    dac1, dac2 : ndarray
        DAC codes written over I²C.
    t_tick, t_start, t_compute, t_compute_end, t_end : ndarray of int
        CPU cycle of the Timer1 compare match, of the step's start (PB0 up), of the start
        and end of ``pam_step`` (PB1) and of the step's end (PB0 down, after both DAC writes).
    f_cpu : float
        CPU clock [Hz].
    """

    variant: str
    adc_z: np.ndarray
    adc_v: np.ndarray
    dac1: np.ndarray
    dac2: np.ndarray
    t_tick: np.ndarray
    t_start: np.ndarray
    t_compute: np.ndarray
    t_compute_end: np.ndarray
    t_end: np.ndarray
    f_cpu: float = F_CPU_HZ

    @property
    def compute_cycles(self) -> np.ndarray:
        """Cycles of ``pam_step`` (control law, inverse model, valve map) per step."""
        return self.t_compute_end - self.t_compute

    @property
    def adc_cycles(self) -> np.ndarray:
        """Cycles of the two ADC conversions per step (simavr's ADC: 13 ADC clocks each)."""
        return self.t_compute - self.t_start

    @property
    def i2c_cpu_cycles(self) -> np.ndarray:
        """Cycles from the end of ``pam_step`` to the end of the second DAC write, in simavr."""
        return self.t_end - self.t_compute_end

    @property
    def loop_cycles(self) -> np.ndarray:
        """Tick to end of step, with the I²C bus time of the datasheet added [cycles]."""
        return self.t_end - self.t_tick + i2c_bus_cycles(self.f_cpu)

    def timing(self) -> dict:
        """Cycles and rates (max over the steps), JSON-ready; see docs/firmware.md."""
        f = float(self.f_cpu)
        loop = int(self.loop_cycles.max())
        ticks = np.diff(self.t_tick)
        delay = (self.t_start - self.t_tick).astype(float)
        return {
            "steps": int(self.dac1.size),
            "cycles_per_step": int(self.compute_cycles.max()),
            "cycles_per_step_min": int(self.compute_cycles.min()),
            "cycles_per_step_mean": float(self.compute_cycles.mean()),
            "adc_cycles": int(self.adc_cycles.max()),
            "i2c_cpu_cycles": int(self.i2c_cpu_cycles.max()),
            "i2c_bus_cycles": i2c_bus_cycles(f),
            "tick_to_step_cycles_max": int(delay.max()),
            "loop_cycles_max": loop,
            "step_time_max_s": loop / f,
            "max_loop_rate_Hz": f / loop,
            "tick_period_cycles": int(np.median(ticks)) if ticks.size else None,
            "measured_rate_Hz": f / float(np.median(ticks)) if ticks.size else None,
            "sampling_jitter_s_rms": float(np.std(delay)) / f,
            "overruns": int(np.count_nonzero(self.t_end[:-1] > self.t_tick[1:])),
        }


def _parse(lines: list[str], n: int) -> np.ndarray:
    try:
        data = np.array([[int(x) for x in line.split()] for line in lines], dtype=np.int64)
    except ValueError:
        raise RunError("the simavr harness answered something that is not a step line") from None
    if data.shape != (n, 7):
        raise RunError(f"the simavr harness answered {data.shape[0]} of {n} steps")
    return data


def _harness_error(proc_stderr: str, code: int) -> RunError:
    lines = [ln for ln in proc_stderr.strip().splitlines() if ln.startswith("error:")]
    msg = lines[-1][6:].strip() if lines else f"exit status {code}"
    return RunError(f"simavr harness: {msg}")


def run_vector(fw: FirmwareBuild, variant: str, adc_z, adc_v, timeout: float = 600.0) -> PILRun:
    """Run the firmware in simavr on a vector of ADC codes, one control step per entry.

    Parameters
    ----------
    fw : FirmwareBuild
        A build with the harness (``pamident.firmware.build.build()``).
    variant : {"expf", "table"}
        Which firmware.
    adc_z, adc_v : array_like of int
        ADC codes 0..1023.
    timeout : float
        Wall-clock limit [s].

    Returns
    -------
    PILRun
    """
    adc_z = np.asarray(adc_z, dtype=int)
    adc_v = np.asarray(adc_v, dtype=int)
    text = "".join(f"{a} {b}\n" for a, b in zip(adc_z.tolist(), adc_v.tolist()))
    try:
        proc = subprocess.run([str(fw.harness), str(fw.elf[variant]), str(F_CPU_HZ)], input=text,
                              capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise RunError(f"{fw.harness}: the simavr harness was not built") from None
    except subprocess.TimeoutExpired:
        raise RunError(f"simavr took more than {timeout:g} s for {adc_z.size} steps") from None
    if proc.returncode != 0:
        raise _harness_error(proc.stderr, proc.returncode)
    d = _parse(proc.stdout.splitlines(), adc_z.size)
    return PILRun(variant, adc_z, adc_v, d[:, 0], d[:, 1], d[:, 2], d[:, 3], d[:, 4], d[:, 5],
                  d[:, 6])


class SimavrController:
    """The firmware in simavr as a controller: ``ctrl(adc_z, adc_v) -> (dac1, dac2)``.

    One harness process answers one step per call through its pipes; use as a context
    manager (or call :meth:`close`). Every call is one timer period of the firmware.

    Parameters
    ----------
    fw : FirmwareBuild
        A build with the harness.
    variant : {"expf", "table"}
        Which firmware.
    """

    def __init__(self, fw: FirmwareBuild, variant: str = "expf"):
        self.variant = variant
        self.steps: list[list[int]] = []
        try:
            self._proc = subprocess.Popen([str(fw.harness), str(fw.elf[variant]), str(F_CPU_HZ)],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          stderr=subprocess.PIPE, text=True, bufsize=1)
        except FileNotFoundError:
            raise RunError(f"{fw.harness}: the simavr harness was not built") from None

    def __call__(self, adc_z: int, adc_v: int) -> tuple[int, int]:
        stdin, stdout, stderr = self._proc.stdin, self._proc.stdout, self._proc.stderr
        assert stdin is not None and stdout is not None and stderr is not None  # all pipes
        try:
            stdin.write(f"{int(adc_z)} {int(adc_v)}\n")
            stdin.flush()
            line = stdout.readline()
        except BrokenPipeError:
            line = ""
        if not line:
            self._proc.wait(timeout=10)
            raise _harness_error(stderr.read(), self._proc.returncode)
        values = [int(x) for x in line.split()]
        self.steps.append(values)
        return values[0], values[1]

    def describe(self) -> str:
        """One line: which arithmetic this is."""
        return f"the Atmega328p firmware ({self.variant}) in simavr"

    def close(self) -> None:
        """End the harness (it exits at the end of its input)."""
        if self._proc.poll() is None:
            assert self._proc.stdin is not None  # opened as a pipe
            self._proc.stdin.close()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class KernelController:
    """The simulator's own controller (float64, tabulated gains), as a code-to-code callable.

    It repeats the sampled branch of the kernel of :mod:`pamident.seat.kernel` operation for
    operation, so that :func:`cosimulate` with it reproduces :func:`pamident.seat.plant.simulate`
    to the last bits: the check that the co-simulation's loop is the simulator's.

    Parameters
    ----------
    profile : ControllerProfile
        A sampled profile with ADC and DAC.
    muscle : Muscle
        The muscle model.
    gains : ControlGains
        Control gains.
    valve : ValveParams
        The valve (Eq. 6 and its range).
    passive : PassiveParams
        The passive sub-system (its free stroke sets the gain table's span).
    mounting : pamident.seat.mounting.Mounting, optional
        How the muscles are mounted (default: the seat's default, as the simulator's).
    """

    def __init__(self, profile, muscle, gains, valve, passive, mounting=None):
        self.p = profile
        zgrid, self.g1, self.g2, _ = _linear_gain_table(muscle, passive.zb, mounting)
        self.tlo = zgrid[0]
        self.tinvh = (zgrid.size - 1) / (zgrid[-1] - zgrid[0])
        self.p0 = muscle.geometry.p0
        self.pmaxabs = muscle.geometry.p_max
        self.km, self.umax = valve.km, valve.u_max
        self.ka1, self.ka2 = gains.ka1, gains.ka2
        self.alsb = profile.adc_ref / 2**profile.adc_bits
        self.dlsb = profile.dac_range / 2**profile.dac_bits
        self.dmax = 2**profile.dac_bits - 1

    def _gains(self, z):
        g1, g2 = self.g1, self.g2
        x = (z - self.tlo) * self.tinvh
        last = len(g1) - 1
        if x <= 0.0:
            return g1[0], g2[0]
        if x >= last:
            return g1[last], g2[last]
        i = int(x)
        f = x - i
        return g1[i] + f * (g1[i + 1] - g1[i]), g2[i] + f * (g2[i + 1] - g2[i])

    def __call__(self, adc_z: int, adc_v: int) -> tuple[int, int]:
        p = self.p
        s0, s1 = p.sensor_span
        sspan = s1 - s0
        zm = p.z_range[0] + (adc_z * self.alsb / p.divider - s0) * (p.z_range[1] - p.z_range[0]) / sspan
        vm = p.vel_range[0] + (adc_v * self.alsb / p.divider - s0) * (p.vel_range[1] - p.vel_range[0]) / sspan
        fstar = -self.ka1 * vm - self.ka2 * zm
        fa1 = max(fstar, 0.0)
        fa2 = max(-fstar, 0.0)
        ca, cb = self._gains(zm)
        q1 = q2 = self.p0
        if fa1 > 0.0:
            q1 = self.p0 + fa1 / ca if ca > 0.0 else self.pmaxabs
        if fa2 > 0.0:
            q2 = self.p0 + fa2 / cb if cb > 0.0 else self.pmaxabs
        codes = []
        for q in (q1, q2):
            q = min(max(q, self.p0), self.pmaxabs)
            w = min(max(q / self.km, 0.0), self.umax)
            codes.append(int(min(max(math.floor(w / p.amp_gain / self.dlsb + 0.5), 0.0), self.dmax)))
        return codes[0], codes[1]

    def describe(self) -> str:
        """One line: which arithmetic this is."""
        return "the simulator's float64 controller (tabulated gains)"


def cosimulate(platform, controller, seat=None, *, muscle=None, passive=None, profile=None,
               gains=None, valve=None, internal_rate: float = 10_000.0, seed: int = 0):
    """Simulate the seat with a code-to-code controller in the loop (a Python plant loop).

    The plant, its numerics and the controller instants are those of
    :func:`pamident.seat.plant.simulate` (module docstring there); what differs is who computes
    the valve commands: ``controller(adc_z, adc_v) -> (dac1, dac2)`` is called at every
    controller instant with the ADC codes of the sensors (saturation, divider and
    ⌊V/LSB⌋ as in the simulator, plus the profile's input noise drawn from ``seed``), and
    its DAC codes reach the valves ``latency`` samples later through the amplifier.

    Parameters
    ----------
    platform : Excitation, PlatformMotion or pandas.DataFrame
        Platform motion (:func:`pamident.seat.motion.platform_motion`).
    controller : callable
        ``(adc_z, adc_v) -> (dac1, dac2)``: a :class:`~pamident.firmware.twin.Twin`,
        :class:`SimavrController` or :class:`KernelController`.
    seat : pamident.seat.Seat, optional
        The seat (default: the shipped seat with the ``atmega328p`` profile); the keyword
        families below replace its parts, as in :func:`pamident.seat.plant.simulate`.
    muscle : Muscle, optional
        Muscle model (default: the shipped muscle).
    passive : PassiveParams, optional
        Passive sub-system (default: the shipped seat).
    gains : ControlGains, optional
        Control gains (default: the paper's).
    valve : ValveParams, optional
        Valve map and dynamics (default: as :func:`pamident.seat.plant.simulate`).
    profile : ControllerProfile or str, optional
        A sampled profile with ADC and DAC (default: the seat's, ``atmega328p``). Timing jitter is not
        resolved here: a profile with jitter raises (use ``get_profile(..., jitter=0)``).
    internal_rate : float
        Internal integration rate [Hz], rounded up to a multiple of the input rate.
    seed : int
        Seed of the sensor noise.

    Returns
    -------
    pamident.seat.plant.SimulationResult
        With ``engine`` ``"cosim: <controller>"``.
    """
    from pamident.seat.plant import initial_command, platform_motion
    from pamident.seat.seat import Seat
    from pamident.seat.valves import valve_target

    motion = platform_motion(platform)
    seat = seat if seat is not None else Seat()
    overrides = {k: v for k, v in (("muscle", muscle), ("passive", passive), ("gains", gains),
                                   ("valve", valve), ("controller", profile)) if v is not None}
    if overrides:
        seat = seat.with_(**overrides)
    muscle, passive, gains, valve, prof = (seat.muscle, seat.passive, seat.gains, seat.valve,
                                           seat.controller)
    if prof.mode != "sampled" or not prof.adc_bits or not prof.dac_bits:
        raise UsageError(f"co-simulation needs a sampled controller with ADC and DAC, not {prof.name!r}")
    if prof.jitter > 0:
        raise UsageError("co-simulation does not resolve timing jitter; use a profile with jitter=0")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"seed must be an integer ≥ 0, got {seed!r}")
    fs = motion.fs
    r = max(1, int(math.ceil(internal_rate / fs - 1e-9)))
    rate_int = r * fs
    if prof.rate > rate_int:
        raise UsageError(f"controller rate {prof.rate:g} Hz exceeds the internal rate {rate_int:g} Hz")
    dt = 1.0 / rate_int
    n_in = motion.time.size
    n_steps = (n_in - 1) * r
    zgrid, g1, g2, table_info = _linear_gain_table(muscle, passive.zb, seat.mounting)
    # controller instants, as the simulator's schedule without jitter
    k = np.arange(int(math.floor(n_steps / rate_int * prof.rate)) + 1)
    samp = np.rint(np.maximum(k * (1.0 / prof.rate), 0.0) * rate_int).astype(np.int64)
    samp = samp[samp <= n_steps]
    n_dead = int(round(valve.dead_time * rate_int))
    rng = np.random.default_rng(seed)
    if prof.input_noise > 0:
        noise = rng.standard_normal((2, samp.size)) * prof.input_noise
    else:
        noise = np.zeros((2, samp.size))
    u_init = initial_command(prof, valve, muscle.geometry.p0)
    p_init = float(valve_target(u_init, valve))
    out = _loop(motion, r, dt, n_steps, samp, prof.latency, n_dead, noise, controller, prof,
                passive, valve, muscle, gains, g1, g2, zgrid, u_init, p_init)
    if not np.all(np.isfinite(out)):
        raise RunError("the co-simulation diverged (non-finite state)")
    from pamident.seat.plant import SimulationResult

    describe = getattr(controller, "describe", lambda: type(controller).__name__)()
    notes = [f"co-simulation: valve commands from {describe}"]
    return SimulationResult(
        time=motion.time - motion.time[0], platform_acc=motion.acceleration,
        platform_vel=motion.velocity, body_acc=out[:, 2], body_vel=out[:, 1] + motion.velocity,
        z=out[:, 0], p1=out[:, 3], p2=out[:, 4], u1=out[:, 5], u2=out[:, 6],
        force_demand=out[:, 7], force_achieved=out[:, 8], z_measured=out[:, 9],
        vel_measured=out[:, 10], fs=fs, seat=seat, internal_rate=rate_int,
        requested_internal_rate=float(internal_rate), seed=int(seed), engine=f"cosim: {describe}",
        source=dict(motion.source), gain_table=table_info, notes=notes)


def _loop(motion, r, dt, n_steps, samp, latency, n_dead, noise, controller, prof, passive,
          valve, muscle, gains, g1, g2, zgrid, u_init, p_init) -> np.ndarray:
    """The fixed-step loop of pamident.seat.plant._kernel (sampled mode), controller outside."""
    from pamident.seat.passive import passive_force_scalar as pf

    acc = motion.acceleration.tolist()
    vel = motion.velocity.tolist()
    g1l, g2l = g1.tolist(), g2.tolist()
    tlo = float(zgrid[0])
    tinvh = (zgrid.size - 1) / (zgrid[-1] - zgrid[0])
    last = len(g1l) - 1

    def gains_at(z):
        x = (z - tlo) * tinvh
        if x <= 0.0:
            return g1l[0], g2l[0]
        if x >= last:
            return g1l[last], g2l[last]
        i = int(x)
        f = x - i
        a = g1l[i]
        b = g2l[i]
        return a + f * (g1l[i + 1] - a), b + f * (g2l[i + 1] - b)

    kc, zb, kb, kb3, cb, fd0, v0, cv = passive.force_args()
    inv_m1 = 1.0 / passive.m1
    alag = valve.lag_factor(dt)
    pvmax, km = valve.p_max_gauge, valve.km
    zlo, zspan = prof.z_range[0], prof.z_range[1] - prof.z_range[0]
    vlo, vspan = prof.vel_range[0], prof.vel_range[1] - prof.vel_range[0]
    s0, s1 = prof.sensor_span
    sspan = s1 - s0
    div = prof.divider
    alsb = prof.adc_ref / 2**prof.adc_bits
    amax = 2**prof.adc_bits - 1
    dlsb = prof.dac_range / 2**prof.dac_bits
    amp = prof.amp_gain
    ka1, ka2 = gains.ka1, gains.ka2
    nz, nv = noise[0].tolist(), noise[1].tolist()
    n_samp = samp.size
    samp_l = samp.tolist()
    never = n_steps + 1 + n_dead + 1
    appl = [samp_l[i + latency] if i + latency < n_samp else never for i in range(n_samp)]
    applv = [a + n_dead if a < never else never for a in appl]
    pend_u1, pend_u2, pend_f = [0.0] * n_samp, [0.0] * n_samp, [0.0] * n_samp

    n_in = len(acc)
    out = np.zeros((n_in, 11))
    inv_r = 1.0 / r
    half = 0.5 * dt
    z = zd = 0.0
    p1 = p2 = p_init
    u1 = u2 = u_init
    fdem = 0.0
    t1 = min(max(km * u1, 0.0), pvmax)
    t2 = min(max(km * u2, 0.0), pvmax)
    zm, vm = 0.0, vel[0]
    ga, gb = gains_at(z)
    acc_rel = (pf(z, zd, kc, zb, kb, kb3, cb, fd0, v0, cv) + p1 * ga - p2 * gb) * inv_m1 - acc[0]
    i = j = ks = ka = kv = 0
    next_s = samp_l[0] if n_samp else never
    next_a = appl[0] if n_samp else never
    next_v = applv[0] if n_samp else never
    next_ev = min(next_s, next_a, next_v)
    for n in range(n_steps + 1):
        if n == next_ev:
            if n == next_s:
                vp = vel[i] if j == 0 else vel[i] + (vel[i + 1] - vel[i]) * (j * inv_r)
                vbody = zd + vp
                sz = s0 + (z - zlo) * sspan / zspan + nz[ks]
                sv = s0 + (vbody - vlo) * sspan / vspan + nv[ks]
                sz = min(max(sz, s0), s1)
                sv = min(max(sv, s0), s1)
                cz = int(min(max(math.floor(sz * div / alsb), 0.0), amax))
                cvv = int(min(max(math.floor(sv * div / alsb), 0.0), amax))
                zm = zlo + (cz * alsb / div - s0) * zspan / sspan
                vm = vlo + (cvv * alsb / div - s0) * vspan / sspan
                d1, d2 = controller(cz, cvv)
                pend_u1[ks] = d1 * dlsb * amp
                pend_u2[ks] = d2 * dlsb * amp
                pend_f[ks] = -ka1 * vm - ka2 * zm
                ks += 1
                next_s = samp_l[ks] if ks < n_samp else never
            while n == next_a:
                u1, u2, fdem = pend_u1[ka], pend_u2[ka], pend_f[ka]
                ka += 1
                next_a = appl[ka] if ka < n_samp else never
            while n == next_v:
                t1 = min(max(km * pend_u1[kv], 0.0), pvmax)
                t2 = min(max(km * pend_u2[kv], 0.0), pvmax)
                kv += 1
                next_v = applv[kv] if kv < n_samp else never
            next_ev = min(next_s, next_a, next_v)
        if j == 0:
            ga, gb = gains_at(z)
            fm = p1 * ga - p2 * gb
            out[i] = (z, zd, (pf(z, zd, kc, zb, kb, kb3, cb, fd0, v0, cv) + fm) * inv_m1,
                      p1, p2, u1, u2, fdem, fm, zm, vm)
        if n == n_steps:
            break
        p1 = t1 + (p1 - t1) * alag
        p2 = t2 + (p2 - t2) * alag
        j += 1
        if j == r:
            j = 0
            i += 1
            ap = acc[i]
        else:
            ap = acc[i] + (acc[i + 1] - acc[i]) * (j * inv_r)
        vh = zd + half * acc_rel
        z += dt * vh
        vpred = vh + half * acc_rel
        ga, gb = gains_at(z)
        acc_rel = (pf(z, vpred, kc, zb, kb, kb3, cb, fd0, v0, cv) + p1 * ga - p2 * gb) * inv_m1 - ap
        zd = vh + half * acc_rel
    return out


def quiet_profile(profile="atmega328p"):
    """The profile with timing jitter and input noise off (for like-for-like comparisons).

    Parameters
    ----------
    profile : ControllerProfile or str
        The profile to modify.
    """
    from pamident.seat.controller import get_profile

    return replace(get_profile(profile), jitter=0.0, input_noise=0.0,
                   name=f"{get_profile(profile).name} (no jitter, no noise)")
