"""Design studies of the seat: sweeps of its parameters, gain tuning and robustness to the
uncertainty of its identified parameters, computed in batches of the compiled kernel on
local processes or a dask cluster (``docs/design.md``)."""

from pamident._lazy import attach

_EXPORTS = {
    "Task": "executors",
    "run_task": "executors",
    "make_tasks": "executors",
    "evaluate": "executors",
    "open_executor": "executors",
    "SerialExecutor": "executors",
    "LocalExecutor": "executors",
    "DaskExecutor": "executors",
    "TASK_SIZE": "executors",
    "METRICS": "executors",
    "GridAxis": "grid",
    "grid_axis": "grid",
    "parse_axis": "grid",
    "grid_points": "grid",
    "point_changes": "grid",
    "ParameterUncertainty": "robustness",
    "RobustnessResult": "robustness",
    "monte_carlo": "robustness",
    "BAND": "robustness",
    "SweepSpec": "sweep",
    "SweepResult": "sweep",
    "run_sweep": "sweep",
    "read_results": "sweep",
    "write_results": "sweep",
    "pareto_front": "sweep",
    "SETTINGS_KEY": "sweep",
    "CHECKPOINT_S": "sweep",
    "TuneLimits": "tune",
    "TuneResult": "tune",
    "tune_gains": "tune",
    "PAPER_GAINS": "tune",
    "violation": "tune",
    "DEFAULT_AIR_POWER_W": "tune",
    "TRAVEL_MARGIN": "tune",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)
