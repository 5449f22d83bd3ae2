"""Docstring conventions of pamident that reStructuredText does not share.

pamident's docstrings are written to be read as plain text first (``help()``, an IDE's
tooltip) and rendered second. They write absolute values and magnitudes as ``|z|``,
``|H1|``, ``|force|``, which reStructuredText would take for substitution references
("Undefined substitution referenced"). No docstring of the package uses substitutions, so
this extension escapes every ``|`` outside inline literals, roles (``:math:`|x|```),
literal blocks and directive bodies before numpydoc and autodoc parse the text.

Two more conveniences of the same kind:

* A citation of a documentation page, ``docs/formats.md#pam-forces-csv``, becomes a link
  to that page and section (the text stays the citation a reader of ``help()`` sees).
* A constant without a ``#:`` comment would show the docstring of its type ("Built-in
  immutable sequence..."); it shows nothing instead.
"""

from __future__ import annotations

import re

#: Inline pieces whose content is left alone: ``literal``, :role:`content`, `interpreted`.
_PROTECTED = re.compile(r"``.+?``|:[\w:.+-]+:`[^`]*`|`[^`]*`_{0,2}")


#: A citation of a documentation page: docs/<page>.md with an optional #section.
_DOCS_REF = re.compile(r"(?<![\w/`<])docs/((?:[\w-]+/)*[\w-]+)\.md(?:#([a-z0-9-]+))?")


def _plain(text: str, prefix: str) -> str:
    """Escape bars and link docs citations in text outside inline markup."""
    text = text.replace("|", r"\|")
    if prefix is None:
        return text

    def link(m):
        target = prefix + m.group(1) + ".html" + (f"#{m.group(2)}" if m.group(2) else "")
        return f"`{m.group(0)} <{target}>`__"

    return _DOCS_REF.sub(link, text)


def _escape_line(line: str, prefix: str | None = None) -> str:
    out = []
    pos = 0
    for m in _PROTECTED.finditer(line):
        out.append(_plain(line[pos:m.start()], prefix))
        out.append(m.group(0))
        pos = m.end()
    out.append(_plain(line[pos:], prefix))
    return "".join(out)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def escape_bars(lines: list[str], prefix: str | None = None) -> list[str]:
    """``lines`` with ``|`` escaped wherever reStructuredText would read markup into it.

    Parameters
    ----------
    lines : list of str
        Docstring lines.
    prefix : str, optional
        Relative URL from the page being written to the root of the documentation
        (``"../../"``); given, citations of ``docs/<page>.md`` become links.

    Returns
    -------
    list of str
        The same lines; text outside literal blocks, directive bodies and inline literals
        has ``|`` replaced by ``\\|``.

    Examples
    --------
    >>> escape_bars(["F = 0 for |z| < zb, ``|z|`` kept", "", "::", "", "    |x|"])
    ['F = 0 for \\\\|z\\\\| < zb, ``|z|`` kept', '', '::', '', '    |x|']
    """
    out = []
    block_indent = None  # indentation of the line that opened a literal block or directive
    for line in lines:
        stripped = line.strip()
        if block_indent is not None:
            if not stripped or _indent(line) > block_indent:
                out.append(line)
                continue
            block_indent = None
        opens = stripped.endswith("::") or (stripped.startswith(".. ") and "::" in stripped)
        if opens and not stripped.startswith(".. ["):
            out.append(_escape_line(line, prefix) if not stripped.startswith("..") else line)
            block_indent = _indent(line)
            continue
        out.append(_escape_line(line, prefix))
    return out


def _process(app, what, name, obj, options, lines):
    type_doc = getattr(type(obj), "__doc__", None)
    if what in ("data", "attribute") and isinstance(type_doc, str) and \
            "\n".join(lines).strip() == type_doc.strip():
        lines[:] = []  # the type's own docstring says nothing about the constant
        return
    depth = app.env.docname.count("/") if app.env.docname else 0
    lines[:] = escape_bars(lines, "../" * depth)


def setup(app):
    # before numpydoc (priority 500) reads the sections
    app.connect("autodoc-process-docstring", _process, priority=100)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
