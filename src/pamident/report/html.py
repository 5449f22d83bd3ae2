"""The report's HTML: one page per executed notebook, figure thumbnails, and the index.

A notebook's page is nbconvert's ``lab`` template [1]_ with a navigation bar back to the
index, code cells folded under "code" (the ``parameters`` cell left open) and an anchor
``fig-K`` before the K-th figure, so the index can link each thumbnail to its figure. The
index (:func:`render_index`) shows the "at a glance" headline values, the paper's claims
(the ledger a notebook publishes as :data:`CLAIMS_ITEM`: claim / paper / pamident / verdict
/ reason), the notebooks with status and time, then per notebook its figure thumbnails and
every value it published (:mod:`pamident.report.published`). Nothing here executes a notebook or writes a file: the
runner (:mod:`pamident.report.runner`) does, and hands the text and bytes made here to
:mod:`pamident.io.outputs`.

References
----------
.. [1] nbconvert — converting notebooks to other formats, https://nbconvert.readthedocs.io
"""

from __future__ import annotations

import html
import io
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from pamident.report.measured import KEY_NUMBERS_ITEM
from pamident.report.published import format_value

if TYPE_CHECKING:  # pragma: no cover
    from pamident.report.runner import ReportResult

__all__ = ["THUMB_SIZE", "CLAIMS_ITEM", "CLAIMS_COLUMNS", "render_page", "thumbnail",
           "render_index"]

#: Largest thumbnail size in the index [px] (width, height).
THUMB_SIZE = (480, 360)


_PAGE_TEMPLATE = r"""{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{% block extra_css %}
<style type="text/css">
  main { max-width: 1100px; margin: 0 auto; }
  nav.pam-nav { font: 14px/1.4 system-ui, sans-serif; padding: 8px 0 14px; color: #555;
                border-bottom: 1px solid #ddd; margin-bottom: 12px; }
  nav.pam-nav a { color: #1f5fa8; text-decoration: none; }
  nav.pam-nav .pam-failed { color: #b00020; font-weight: 600; }
  details.pam-code > summary { cursor: pointer; color: #777; font: 12px system-ui, sans-serif;
                               padding: 2px 0 2px 4px; list-style-position: inside; }
  details.pam-code[open] > summary { color: #444; }
  .jp-RenderedImage img { max-width: 100%; height: auto; }
  /* JupyterLab breaks preformatted output anywhere (word-break: break-all), which cuts
     words and the aligned columns of printed reports; keep lines whole and scroll. */
  .jp-OutputArea-output pre { word-break: normal; overflow-wrap: normal; white-space: pre;
                              overflow-x: auto; }
</style>
{% endblock extra_css %}
{%- block body_header -%}
{{ super() }}
<nav class="pam-nav"><a href="index.html">&larr; report index</a>
&nbsp;·&nbsp; {{ resources.pamident.source | e }}
&nbsp;·&nbsp; executed {{ resources.pamident.when | e }} in {{ resources.pamident.elapsed | e }}
{%- if resources.pamident.failure %} &nbsp;·&nbsp; <span class="pam-failed">{{ resources.pamident.failure | e }}</span>{% endif %}
</nav>
{%- endblock body_header -%}
{% block input_group -%}
{%- set tags = cell.metadata.get('tags', []) -%}
{%- set params = 'parameters' in tags or 'injected-parameters' in tags -%}
<details class="pam-code"{% if params %} open{% endif %}><summary>{{ ('injected parameters' if 'injected-parameters' in tags else 'parameters') if params else 'code' }}</summary>
{{ super() }}
</details>
{%- endblock input_group %}
{% block data_png scoped %}
{%- set anchor = output.metadata.get('pamident', {}).get('anchor') -%}
{%- if anchor %}<a id="{{ anchor }}"></a>{% endif -%}
{{ super() }}
{%- endblock data_png %}
"""


def _exporter():
    import jinja2
    from nbconvert import HTMLExporter

    return HTMLExporter(template_name="lab", template_file="pamident_page.html.j2",
                        extra_loaders=[jinja2.DictLoader({"pamident_page.html.j2": _PAGE_TEMPLATE})],
                        exclude_input_prompt=True, exclude_output_prompt=True)


def render_page(nb, *, source: str, when: str, elapsed: float, failure: str = "") -> str:
    """The HTML page of one executed (or failed) notebook.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The executed notebook; an output carrying ``metadata["pamident"]["anchor"]`` gets
        that id on its image.
    source : str
        The notebook's path as shown in the navigation bar (``notebooks/02_x.ipynb``).
    when : str
        When it was executed, as shown.
    elapsed : float
        Wall time of the execution [s].
    failure : str
        The failure line (empty when every cell ran).
    """
    resources = {"pamident": {"source": source, "when": when, "elapsed": f"{elapsed:.1f} s",
                              "failure": failure}}
    body, _ = _exporter().from_notebook_node(nb, resources=resources)
    return body


def thumbnail(png: bytes) -> bytes:
    """A PNG scaled down to fit :data:`THUMB_SIZE` (aspect ratio kept).

    Parameters
    ----------
    png : bytes
        The full-size PNG file's bytes.
    """
    from PIL import Image  # Pillow is a dependency of matplotlib

    with Image.open(io.BytesIO(png)) as original:
        img = original.convert("RGBA")
        img.thumbnail(THUMB_SIZE, Image.Resampling.LANCZOS)
        buf = io.BytesIO()
        img.save(buf, format="PNG")
    return buf.getvalue()


# ---------------------------------------------------------------------------------------
# the index page
# ---------------------------------------------------------------------------------------

_INDEX_CSS = """
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", sans-serif; color: #222;
       margin: 0; background: #fafafa; }
main { max-width: 1200px; margin: 0 auto; padding: 24px 32px 60px; background: #fff; }
h1 { font-size: 26px; margin: 0 0 4px; } h2 { font-size: 20px; margin: 34px 0 8px;
     border-bottom: 1px solid #e3e3e3; padding-bottom: 4px; }
h3 { font-size: 16px; margin: 22px 0 6px; } h3 a { color: inherit; }
.sub { color: #666; margin: 0 0 18px; } a { color: #1f5fa8; text-decoration: none; }
a:hover { text-decoration: underline; }
table { border-collapse: collapse; margin: 6px 0 14px; font-size: 14px; }
th, td { padding: 3px 10px; border-bottom: 1px solid #eee; text-align: right; }
th { background: #f3f5f8; font-weight: 600; } td:first-child, th:first-child { text-align: left; }
td.txt { text-align: left; }
.badge { display: inline-block; padding: 0 7px; border-radius: 4px; color: #fff;
         font: 600 12px/1.6 system-ui, sans-serif; }
.b-recorded { background: #1b7f3b; } .b-simulated { background: #6c757d; }
.b-unusable { background: #b00020; }
.ok { color: #1b7f3b; font-weight: 600; } .failed { color: #b00020; font-weight: 600; }
.banner { background: #fdecee; border: 1px solid #f5c2c7; color: #842029; padding: 10px 14px;
          border-radius: 6px; margin: 10px 0; }
dl.values { display: grid; grid-template-columns: max-content auto; gap: 2px 18px; margin: 6px 0 12px; }
dl.values dt { color: #555; } dl.values dd { margin: 0; font-variant-numeric: tabular-nums; }
.note { color: #666; font-size: 13px; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(300px, 1fr)); gap: 14px;
           margin: 8px 0 12px; }
h4 { font-size: 14px; margin: 14px 0 4px; }
figure { margin: 0; border: 1px solid #e5e5e5; border-radius: 6px; padding: 8px; background: #fff; }
figure img { width: 100%; height: auto; display: block; }
figcaption { font-size: 13px; color: #444; margin-top: 6px; }
table.claims td { text-align: left; vertical-align: top; max-width: 360px; }
.v-reproduced { color: #1b7f3b; font-weight: 600; } .v-partly { color: #b26a00; font-weight: 600; }
.v-not { color: #b00020; font-weight: 600; }
"""

#: Name of the published table that the index shows as the claims ledger
#: (:meth:`pamident.paper.claims.Ledger.to_frame`, published by notebook 11).
CLAIMS_ITEM = "claims_ledger"
#: Columns of the ledger the index shows, after the claim id.
CLAIMS_COLUMNS = ("where", "paper", "pamident", "verdict", "reason")


def _claims_html(run, item: Mapping, out) -> str:
    """The ledger section of the index: claim / paper / pamident / verdict (with the reason)."""
    value = item["value"]
    cols = list(value["columns"])
    want = [c for c in CLAIMS_COLUMNS if c in cols]
    index = {c: cols.index(c) for c in want}
    counts: dict = {}
    rows = []
    for claim, row in zip(value["index"], value["data"]):
        verdict = str(row[index["verdict"]]) if "verdict" in index else ""
        counts[verdict] = counts.get(verdict, 0) + 1
        cells = [f"<td>{html.escape(str(claim))}</td>"]
        for c in want:
            klass = f" class='v-{html.escape(verdict)}'" if c == "verdict" else ""
            cells.append(f"<td{klass}>{html.escape(format_value(row[index[c]]))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    href = run.page.relative_to(out).as_posix() if run.page else "#"
    tally = ", ".join(f"{n} {html.escape(k)}" for k, n in counts.items())
    head = "".join(f"<th>{html.escape(c)}</th>" for c in ["claim", *want])
    return (f"<h2>The paper's claims</h2><p class='note'>{tally} — every statement of the "
            f"paper about its results, measured on the simulated seat "
            f"(<a href='{html.escape(href)}'>{html.escape(run.title)}</a>).</p>"
            f"<table class='claims'><tr>{head}</tr>{''.join(rows)}</table>")


def _cell_html(value: Any, fmt: str | None = None) -> str:
    text = html.escape(format_value(value, fmt))
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    return f"<td>{text}</td>" if numeric else f'<td class="txt">{text}</td>'


def _item_html(item: Mapping) -> str:
    label = html.escape(str(item.get("label") or item.get("name")))
    unit = item.get("unit")
    fmt = item.get("fmt")
    note = f'<div class="note">{html.escape(item["note"])}</div>' if item.get("note") else ""
    kind = item.get("kind")
    value: Any = item.get("value")
    if kind == "table":
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in
                       [value.get("index_name") or "", *value["columns"]])
        rows = "".join(
            "<tr>" + _cell_html(idx) + "".join(_cell_html(v, fmt) for v in row) + "</tr>"
            for idx, row in zip(value["index"], value["data"]))
        return f"<h4>{label}</h4>{note}<table><tr>{head}</tr>{rows}</table>"
    if kind == "mapping":
        rows = "".join(f"<tr><td>{html.escape(str(k))}</td>{_cell_html(v, fmt)}</tr>"
                       for k, v in value.items())
        return f"<h4>{label}</h4>{note}<table>{rows}</table>"
    if kind == "list":
        text = ", ".join(html.escape(format_value(v, fmt)) for v in value)
    else:
        text = html.escape(format_value(value, fmt))
    text += f" {html.escape(unit)}" if unit else ""
    return f"<dt>{label}</dt><dd>{text}{note}</dd>"


def _badge(kind: str) -> str:
    return f"<span class='badge b-{kind}'>{kind.upper()}</span>"


def _recordings_html(result: ReportResult) -> str:
    """The recordings section: every file with its role, sha256 and check line."""
    rows = []
    for f in result.recordings:
        kind = "recorded" if f.get("usable") else "unusable"
        rows.append(f"<tr><td><code>{html.escape(f['file'])}</code></td>"
                    f"<td class='txt'>{html.escape(f['role'])}</td><td class='txt'>{_badge(kind)}</td>"
                    f"<td class='txt'><code>{html.escape(f['sha256'][:12])}…</code></td>"
                    f"<td class='txt'>{html.escape(f.get('check') or '')}</td></tr>")
    ignored = "".join(f"<li>{html.escape(line)}</li>" for line in result.ignored)
    bad = result.unusable_lines()
    banner = ("<div class='banner'><b>Unusable recordings</b> (their figures are simulated):<br>"
              + "<br>".join(html.escape(b) for b in bad) + "</div>") if bad else ""
    return (f"<h2>Recordings</h2><p class='note'>From <code>{html.escape(str(result.recordings_folder))}"
            f"</code>; roles without a usable file are simulated.</p>{banner}"
            "<table><tr><th>file</th><th>role</th><th>status</th><th>sha256</th><th>check</th></tr>"
            + "".join(rows) + "</table>"
            + (f"<p class='note'>Files without a role:</p><ul class='note'>{ignored}</ul>" if ignored else ""))


def _key_numbers_html(rows) -> str:
    """The key numbers per class and controller, each with its source badge."""
    body = []
    for k in rows:
        src = k["source"]
        badge = _badge("simulated") if src == "simulated" else \
            f"{_badge('recorded')} <code>{html.escape(src)}</code>"
        body.append(f"<tr><td>{html.escape(k['class'])}</td><td class='txt'>{html.escape(k['controller'])}</td>"
                    f"<td class='txt'>{html.escape(k['quantity'])}</td>{_cell_html(k['value'])}"
                    f"<td class='txt'>{html.escape(k['unit'])}</td><td class='txt'>{badge}</td></tr>")
    return ("<h2>Key numbers</h2><p class='note'>Per class and controller; a recorded number "
            "is what <code>pamident analyze FILE</code> gives for that file.</p>"
            "<table><tr><th>class</th><th>controller</th><th>quantity</th><th>value</th>"
            "<th>unit</th><th>source</th></tr>" + "".join(body) + "</table>")


def render_index(result: ReportResult) -> str:
    """The HTML text of the index page of a build.

    Parameters
    ----------
    result : ReportResult
        The build.
    """
    from pamident import __version__

    out = result.out_dir
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>pamident report</title><style>{_INDEX_CSS}</style></head><body><main>",
             "<h1>pamident — reproduction report</h1>",
             "<p class='sub'>I. Maciejewski et al., <i>Controller of Pneumatic Muscles Implemented in "
             "Active Seat Suspension</i>, Appl. Sci. 14(14) 6385, 2024 "
             "(<a href='https://doi.org/10.3390/app14146385'>doi:10.3390/app14146385</a>). "
             + ("Series marked RECORDED come from the researcher's recordings; everything else is "
                "simulated; " if result.recordings_folder else
                "All data shipped with pamident are synthetic; ")
             + "every number below was computed by "
             f"the notebooks in this build ({time.strftime('%Y-%m-%d %H:%M')}, pamident {__version__}, "
             f"{result.elapsed:.0f} s).</p>"]
    if not result.ok:
        lines = "<br>".join(html.escape(s) for s in result.failure_lines())
        parts.append(f"<div class='banner'><b>Build failed.</b><br>{lines}</div>")
    glance = [(r, it) for r in result.runs for it in r.published
              if it.get("headline") and it.get("kind") in ("scalar", "list")]
    if glance:
        parts.append("<h2>At a glance</h2><table><tr><th>quantity</th><th>value</th>"
                     "<th>compare with</th><th>from</th></tr>")
        for r, it in glance:
            href = r.page.relative_to(out).as_posix() if r.page else "#"
            value = format_value(it["value"], it.get("fmt")) + (f" {it['unit']}" if it.get("unit") else "")
            parts.append(f"<tr><td>{html.escape(str(it.get('label') or it['name']))}</td>"
                         f"<td>{html.escape(value)}</td><td class='txt'>{html.escape(it.get('note') or '')}</td>"
                         f"<td class='txt'><a href='{html.escape(href)}'>{html.escape(r.name[:2])}</a></td></tr>")
        parts.append("</table>")
    if result.recordings_folder:
        parts.append(_recordings_html(result))
    if result.key_numbers:
        parts.append(_key_numbers_html(result.key_numbers))
    parts.extend(_claims_html(r, it, out) for r in result.runs for it in r.published
                 if it.get("name") == CLAIMS_ITEM and it.get("kind") == "table")
    parts.append("<h2>Notebooks</h2><table><tr><th>notebook</th><th>status</th><th>time [s]</th>"
                 "<th>figures</th></tr>")
    for r in result.runs:
        link = (f"<a href='{html.escape(r.page.relative_to(out).as_posix())}'>{html.escape(r.title)}</a>"
                if r.page else html.escape(r.title))
        status = ("<span class='ok'>ok</span>" if r.failure is None else
                  f"<span class='failed'>failed at cell {r.failure.cell}</span>")
        parts.append(f"<tr><td>{link}<div class='note'>{html.escape(r.source.name)}</div></td>"
                     f"<td class='txt'>{status}</td><td>{r.elapsed:.1f}</td><td>{len(r.figures)}</td></tr>")
    parts.append("</table>")
    parts.append("<h2>Figures and key numbers</h2>")
    for r in result.runs:
        if not (r.figures or r.published):
            continue
        href = r.page.relative_to(out).as_posix() if r.page else "#"
        parts.append(f"<h3><a href='{html.escape(href)}'>{html.escape(r.title)}</a></h3>")
        if r.figures:
            parts.append("<div class='gallery'>")
            for f in r.figures:
                target = f"{f.page.relative_to(out).as_posix()}#{f.anchor}"
                parts.append(
                    f"<figure><a href='{html.escape(target)}'><img loading='lazy' "
                    f"alt='{html.escape(f.caption)}' src='{html.escape(f.thumb.relative_to(out).as_posix())}'>"
                    f"</a><figcaption>{f.number}. {html.escape(f.caption)} · "
                    f"<a href='{html.escape(f.png.relative_to(out).as_posix())}'>PNG</a></figcaption></figure>")
            parts.append("</div>")
        scalars = [it for it in r.published if it.get("kind") in ("scalar", "list")
                   and it.get("name") != KEY_NUMBERS_ITEM]
        if scalars:
            parts.append("<dl class='values'>" + "".join(_item_html(it) for it in scalars) + "</dl>")
        parts.extend(_item_html(it) for it in r.published if it.get("kind") in ("table", "mapping"))
    parts.append("</main></body></html>\n")
    return "\n".join(parts)
