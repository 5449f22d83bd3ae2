"""Sphinx configuration of the pamident documentation (``make docs``).

Pages are MyST Markdown (``*.md``); the API reference is generated from the code
(``_ext/pamident_api.py``) and the command-line options from the argparse parsers
(``_ext/pamident_cli.py``). The build runs with ``-W``: every warning is an error.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))

import pamident  # noqa: E402

project = "pamident"
author = "the pamident developers"
copyright = "2024–2026, the pamident developers"
version = release = pamident.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    # MathJax shipped with the pages (no CDN: the pages render offline)
    "sphinx-mathjax-offline",
    "pamident_docstrings",
    "pamident_api",
    "pamident_cli",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_pending_warnings.txt", "Thumbs.db",
                    ".DS_Store"]
templates_path = []

# -- MyST ---------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# Headings up to level 3 get anchors: code and README cite ``docs/<page>.md#<anchor>``.
myst_heading_anchors = 3

# -- autodoc / numpydoc ---------------------------------------------------------------------
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc Parameters sections carry the types
autodoc_default_options = {"exclude-members": "__init__, __new__"}
autosummary_generate = False        # the pages are written by _ext/pamident_api.py
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# -- HTML -----------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"pamident {release}"
html_theme_options = {
    "description": "pneumatic-muscle seat suspensions: identify, simulate, analyse",
    "page_width": "1180px",
    "sidebar_width": "250px",
    "fixed_sidebar": True,
    "show_relbars": True,
}
html_static_path = ["_static"]
html_css_files = ["pamident.css"]
html_show_sourcelink = False

# -- warnings -------------------------------------------------------------------------------
# pending: fix after merge. Docstrings of modules that other engineers are editing right now
# (identification, signals, seat, plotting, report) hold markup Sphinx warns about. Each such
# warning is listed in docs/_pending_warnings.txt (file:line, where it is reported, message)
# and silenced here, exactly that one and nothing else, until the lead fixes the docstring
# and deletes the entry. An entry that no longer matches anything is reported, so the list
# cannot outlive its warnings.
suppress_warnings: list[str] = []
nitpick_ignore: list[tuple[str, str]] = []

# Every cross-reference must resolve (-n), except to other projects' documentation: the
# pages are built offline, without intersphinx inventories.
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(numpy|scipy|pandas|lmfit|matplotlib|numba|nbclient|"
                                    r"nbconvert|nptdms|control|os|pathlib|collections)(\..*)?")]


def _pending_entries() -> list[dict]:
    import re

    entries = []
    text = (HERE / "_pending_warnings.txt").read_text(encoding="utf-8")
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            origin, where, message = (part.strip() for part in line.split(" | "))
        except ValueError:
            raise ValueError(f"docs/_pending_warnings.txt:{number}: expected "
                             "'FILE:LINE | WHERE | MESSAGE', got {line!r}") from None
        entries.append({"origin": origin, "where": where, "message": re.compile(message),
                        "hits": 0})
    return entries


class _PendingFilter:
    """Drops the warnings listed in docs/_pending_warnings.txt (a logging filter)."""

    def __init__(self, entries):
        self.entries = entries

    def filter(self, record) -> bool:
        from sphinx.util.logging import get_node_location

        location = getattr(record, "location", None)
        if isinstance(location, tuple):
            location = ":".join(map(str, location))
        elif location is not None and not isinstance(location, str):
            location = get_node_location(location) or ""
        location = location or ""
        message = record.getMessage()
        for entry in self.entries:
            if entry["where"] in f"{location} {message}" and entry["message"].search(message):
                entry["hits"] += 1
                return False
        return True


def _install_pending_filter(app, config):
    import logging

    from sphinx.util.logging import NAMESPACE, WarningStreamHandler

    app._pamident_pending = _PendingFilter(_pending_entries())
    for handler in logging.getLogger(NAMESPACE).handlers:
        if isinstance(handler, WarningStreamHandler):
            handler.filters.insert(0, app._pamident_pending)  # before warnings are counted


def _note_read_docs(app, env, docnames):
    # an incremental build re-reads only changed pages; then a warning raised while reading
    # an unchanged page cannot show up, and its entry is not stale
    app._pamident_full_read = set(docnames) >= set(env.found_docs)


def _report_stale_entries(app, exception):
    if exception is None and app.builder.name == "html" and getattr(
            app, "_pamident_full_read", False):
        from sphinx.util import logging as sphinx_logging

        for entry in app._pamident_pending.entries:
            if entry["hits"] == 0:
                sphinx_logging.getLogger("pamident").warning(
                    f"docs/_pending_warnings.txt: no warning matches the entry for "
                    f"{entry['origin']} ({entry['message'].pattern!r}); delete it")


def _reuse_numpydoc_template(app):
    """numpydoc compiles its Jinja template anew for every docstring (about a third of
    the build); compile it once per builder and hand the same one to every call."""
    import numpydoc.numpydoc as numpydoc_ext
    from jinja2.sandbox import SandboxedEnvironment
    from numpydoc import docscrape, docscrape_sphinx
    from sphinx.jinja2glue import BuiltinTemplateLoader

    cache = {}

    def get_doc_object(obj, what=None, doc=None, config=None, builder=None):
        config = {} if config is None else config
        key = id(builder)
        if key not in cache:
            dirs = [str(Path(docscrape_sphinx.__file__).parent / "templates")]
            if builder is not None:
                loader = BuiltinTemplateLoader()
                loader.init(builder, dirs=dirs)
            else:
                from jinja2 import FileSystemLoader

                loader = FileSystemLoader(dirs)
            cache[key] = SandboxedEnvironment(loader=loader).get_template(
                "numpydoc_docstring.rst")
        config["template"] = cache[key]
        return docscrape.get_doc_object(
            obj, what=what, doc=doc, config=config,
            class_doc=docscrape_sphinx.SphinxClassDoc,
            func_doc=docscrape_sphinx.SphinxFunctionDoc,
            obj_doc=docscrape_sphinx.SphinxObjDoc)

    numpydoc_ext.get_doc_object = get_doc_object


def setup(app):
    app.connect("builder-inited", _reuse_numpydoc_template)
    app.connect("config-inited", _install_pending_filter)
    app.connect("env-before-read-docs", _note_read_docs)
    app.connect("build-finished", _report_stale_entries)
