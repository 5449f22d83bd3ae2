"""The report: notebooks executed, published values, HTML pages and the index."""

from pamident._lazy import attach

_EXPORTS = {
    "PUBLISH_ENV": "runner",
    "CACHE_ENV": "runner",
    "DEFAULT_TIMEOUT": "runner",
    "THUMB_SIZE": "runner",
    "format_value": "runner",
    "publish": "runner",
    "read_published": "runner",
    "published_frame": "runner",
    "library_fingerprint": "runner",
    "cache_key": "runner",
    "cached": "runner",
    "PAPER_CLASSES": "runner",
    "PAPER_CONTROLLERS": "runner",
    "fitted_muscle": "runner",
    "paper_simulations": "runner",
    "CellFailure": "runner",
    "FigureRef": "runner",
    "NotebookRun": "runner",
    "ReportResult": "runner",
    "ConsoleProgress": "runner",
    "find_notebooks": "runner",
    "build_report": "runner",
    "render_index": "runner",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)
