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
