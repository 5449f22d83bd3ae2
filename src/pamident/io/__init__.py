"""Reading and writing: commented CSV tables, recordings (MAT, TDMS, LVM), channel maps and
units, sampling clocks, plausibility of units, time series, atomic outputs, synthetic data
files with their ground truth."""

from pamident._lazy import attach

_EXPORTS = {
    "parse_header": "csvio",
    "read_commented_csv": "csvio",
    "row_location": "csvio",
    "coerce_numeric": "csvio",
    "format_header": "csvio",
    "write_commented_csv": "csvio",
    "atomic_path": "outputs",
    "atomic_paths": "outputs",
    "write_text": "outputs",
    "write_bytes": "outputs",
    "to_json_text": "outputs",
    "write_json": "outputs",
    "save_figure": "outputs",
    "FORMATS": "recordings",
    "LVM_END_OF_HEADER": "recordings",
    "supported_suffixes": "recordings",
    "load_table": "recordings",
    "describe": "recordings",
    "read_lvm": "lvm",
    "read_tdms": "tdms",
    "read_mat": "mat",
    "ChannelMap": "channels",
    "ChannelInfo": "channels",
    "apply_channel_map": "channels",
    "propose_mapping": "channels",
    "COLUMN_UNITS": "channels",
    "Clock": "sampling",
    "clock": "sampling",
    "rate_from_step": "sampling",
    "check_column": "plausibility",
    "check_force_test": "plausibility",
    "COLUMNS": "timeseries",
    "MIN_RATE": "timeseries",
    "sampling_rate": "timeseries",
    "validate_timeseries": "timeseries",
    "read_timeseries": "timeseries",
    "write_timeseries": "timeseries",
    "truth_path_for": "truth",
    "write_with_truth": "truth",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)
