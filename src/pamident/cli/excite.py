"""``pamident excite CLASS``: synthesise an ISO 7096 platform excitation (docs/model/excitation.md, docs/cli.md#pamident-excite).

Writes the §5.1 time-series CSV (``time_s``, ``platform_acc_mps2``, ``platform_vel_mps``,
``platform_disp_mm``) with the parameters in its header, prints a summary (rms against the
target, peak platform displacement, band), and optionally the JSON result and a figure.
"""

from __future__ import annotations

from pathlib import Path

from ._common import (
    SERIES_SUFFIXES,
    add_json_option,
    add_plot_option,
    check_outputs,
    check_plot_suffix,
    check_suffix,
    emit,
    int_at_least,
    positive_float,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the ``excite`` sub-command."""
    p = subparsers.add_parser(
        "excite",
        help="synthesise an ISO 7096 excitation (EM1–EM9) as a time-series CSV",
        description="Synthesise a platform acceleration record of an ISO 7096 input "
                    "spectral class whose PSD matches the target, with velocity and "
                    "displacement integrated consistently (bounded stroke). EM3, EM5 and "
                    "EM6 default to the paper's bands 0.5–5, 0.5–12.5 and 0.5–20 Hz.",
    )
    p.add_argument("cls", metavar="CLASS", help="input spectral class: EM1 … EM9")
    p.add_argument("--duration", metavar="S", type=positive_float, default=180.0,
                   help="record length in seconds (default 180)")
    p.add_argument("--fs", metavar="HZ", type=positive_float, default=1000.0,
                   help="sampling rate in Hz (default 1000)")
    p.add_argument("--band", metavar=("LO", "HI"), nargs=2, type=float, default=None,
                   help="frequency band in Hz outside which the signal has no content "
                        "(default: the paper's band, or 0.5 Hz to where G < 1%% of its peak)")
    p.add_argument("--scale", metavar="K", type=positive_float, default=1.0,
                   help="amplitude factor on top of the rms target (default 1)")
    p.add_argument("--seed", metavar="N", type=int_at_least(0), default=0,
                   help="seed of the random generator (default 0)")
    p.add_argument("--method", choices=("random_phase", "gaussian"), default="random_phase",
                   help="random_phase: exact PSD per bin (default); gaussian: random "
                        "amplitudes, matches the target on average")
    p.add_argument("--level", choices=("rms", "psd"), default="rms",
                   help="rms: scale to the class's rms target through its measuring band "
                        "(default); psd: keep G0 as tabulated")
    p.add_argument("-o", "--output", metavar="FILE", type=Path, required=True,
                   help="time-series CSV to write ('-': standard output)")
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Synthesise, then write the CSV (and JSON, figure); returns the exit code."""
    from pamident.signals import excitation

    cls = excitation.get_class(args.cls)
    check_outputs([], [args.output, args.json, args.plot])
    check_suffix(args.output, SERIES_SUFFIXES, "the time series")
    check_plot_suffix(args.plot)

    exc = excitation.synthesize(cls, args.duration, args.fs, band=args.band,
                                scale=args.scale, seed=args.seed, method=args.method,
                                level=args.level)
    return emit(args, str(exc), document=lambda: {**exc.to_dict(), "output": str(args.output)},
                figure=exc.plot, files=[(args.output, exc.to_csv)])
