"""The report: notebooks executed, published values, HTML pages and the index.

:mod:`~pamident.report.published`
    :func:`~pamident.report.published.publish` — a notebook hands a key number or table to the index.
:mod:`~pamident.report.cache`
    :func:`~pamident.report.cache.cached` — expensive results shared between notebooks of one build.
:mod:`~pamident.report.runner`
    :func:`~pamident.report.runner.build_report` — execute the notebooks (nbclient); the build as a
    :class:`~pamident.report.runner.ReportResult`.
:mod:`~pamident.report.html`
    the notebook pages, thumbnails and the index page.
:mod:`~pamident.report.recordings`
    :func:`~pamident.report.recordings.scan_recordings` — a researcher's recordings folder by role,
    its ``map.json``, and the parameters it gives each notebook.
:mod:`~pamident.report.example`
    :func:`~pamident.report.example.write_example_recordings` — a synthetic recordings folder of another seat.
:mod:`~pamident.report.measured`
    :func:`~pamident.report.measured.recorded_experiment` — recorded runs in the figures, the model
    beside each, the key numbers with their source.

Everything is importable from here (``from pamident.report import publish``); the
submodules load on first use. No submodule shares a name with a function it exports
(importing a submodule binds its name on the package, which would shadow the function)."""

from pamident._lazy import attach

_EXPORTS = {
    "CACHE_ENV": "cache",
    "cached": "cache",
    "cache_key": "cache",
    "library_fingerprint": "cache",
    "prune_cache": "cache",
    "THUMB_SIZE": "html",
    "CLAIMS_ITEM": "html",
    "CLAIMS_COLUMNS": "html",
    "render_page": "html",
    "thumbnail": "html",
    "render_index": "html",
    "PUBLISH_ENV": "published",
    "publish": "published",
    "read_published": "published",
    "published_frame": "published",
    "format_value": "published",
    "FORCE_ROLES": "recordings",
    "MAP_FILE": "recordings",
    "READER_OPTIONS": "recordings",
    "PARAMETER_ROLES": "recordings",
    "RecordingFile": "recordings",
    "RecordingSet": "recordings",
    "read_map_file": "recordings",
    "scan_recordings": "recordings",
    "parameters_cell": "recordings",
    "declared_parameters": "recordings",
    "inject_parameters": "recordings",
    "KEY_NUMBERS_ITEM": "measured",
    "KEY_QUANTITIES": "measured",
    "RECORD_COLUMNS": "measured",
    "BADGE_COLORS": "measured",
    "RecordedRun": "measured",
    "check_run": "measured",
    "read_record": "measured",
    "check_file": "measured",
    "identified_seat": "measured",
    "Experiment": "measured",
    "recorded_experiment": "measured",
    "key_numbers": "measured",
    "sources_html": "measured",
    "data_sources_html": "measured",
    "show_html": "measured",
    "OTHER_SEAT": "example",
    "DAQ_CHANNELS": "example",
    "write_example_recordings": "example",
    "DEFAULT_TIMEOUT": "runner",
    "CellFailure": "runner",
    "FigureRef": "runner",
    "NotebookRun": "runner",
    "ReportResult": "runner",
    "ConsoleProgress": "runner",
    "find_notebooks": "runner",
    "build_report": "runner",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)
