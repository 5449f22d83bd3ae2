"""Docstring conventions of pamident that reStructuredText does not share.

pamident's docstrings are written to be read as plain text first (``help()``, an IDE's
tooltip) and rendered second. They write absolute values and magnitudes as ``|z|``,
``|H1|``, ``|force|``, which reStructuredText would take for substitution references
("Undefined substitution referenced"). No docstring of the package uses substitutions, so
this extension escapes every ``|`` outside inline literals, roles (``:math:`|x|```),
literal blocks and directive bodies before numpydoc and autodoc parse the text.
"""

from __future__ import annotations

import re

#: Inline pieces whose content is left alone: ``literal``, :role:`content`, `interpreted`.
_PROTECTED = re.compile(r"``.+?``|:[\w:.+-]+:`[^`]*`|`[^`]*`_{0,2}")


def _escape_line(line: str) -> str:
    out = []
    pos = 0
    for m in _PROTECTED.finditer(line):
        out.append(line[pos:m.start()].replace("|", r"\|"))
        out.append(m.group(0))
        pos = m.end()
    out.append(line[pos:].replace("|", r"\|"))
    return "".join(out)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def escape_bars(lines: list[str]) -> list[str]:
    """``lines`` with ``|`` escaped wherever reStructuredText would read markup into it.

    Parameters
    ----------
    lines : list of str
        Docstring lines.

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
            out.append(_escape_line(line) if not stripped.startswith("..") else line)
            block_indent = _indent(line)
            continue
        out.append(_escape_line(line))
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = escape_bars(lines)


def setup(app):
    # before numpydoc (priority 500) reads the sections
    app.connect("autodoc-process-docstring", _process, priority=100)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
