"""Published values: a notebook hands a key number or table to the report index.

A notebook calls :func:`publish`::

    from pamident.report import publish
    publish("resonance_Hz", f_res, label="Resonance frequency", unit="Hz")
    publish("fit_parameters", table, label="Fitted muscle parameters")   # a DataFrame

In an interactive session :func:`publish` only displays the value (Markdown for a number,
the table for a DataFrame). When the report runner (:mod:`pamident.report.runner`)
executes the notebook it sets the environment variable :data:`PUBLISH_ENV` to a JSON side
file, and :func:`publish` also records the value there (replacing an earlier value of the
same name). The index shows every published value under the notebook that published it,
in publication order, and values published with ``headline=True`` again in its "At a
glance" table; so a number on the index page is always one the notebook computed in that
run. Side files are deleted before each notebook runs.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pamident.errors import UsageError
from pamident.io.outputs import write_json

__all__ = ["PUBLISH_ENV", "publish", "read_published", "published_frame", "format_value"]

#: Environment variable naming the JSON side file :func:`publish` writes to.
PUBLISH_ENV = "PAMIDENT_PUBLISH"


def _plain(value: Any) -> Any:
    """A JSON-ready copy of a scalar, mapping or sequence (numpy scalars → Python)."""
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if np is not None and isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _encode(value: Any) -> tuple[str, Any]:
    """(kind, JSON payload) of a published value."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover
        pd = None
    if pd is not None and isinstance(value, pd.Series):
        value = value.to_frame()
    if pd is not None and isinstance(value, pd.DataFrame):
        frame = value
        return "table", {
            "columns": [str(c) for c in frame.columns],
            "index": [_plain(i) for i in frame.index.tolist()],
            "index_name": None if frame.index.name is None else str(frame.index.name),
            "data": [[_plain(v) for v in row] for row in frame.itertuples(index=False)],
        }
    if isinstance(value, Mapping):
        return "mapping", _plain(value)
    plain = _plain(value)
    if isinstance(plain, (bool, int, float, str)) or plain is None:
        return "scalar", plain
    if isinstance(plain, list):
        return "list", plain
    raise UsageError(f"publish: cannot publish a {type(value).__name__}; "
                     "give a number, text, a mapping or a pandas DataFrame")


def format_value(value: Any, fmt: str | None = None) -> str:
    """Text of one published scalar: floats with ``fmt`` (default 4 significant digits).

    Parameters
    ----------
    value : object
        A number, text, ``None`` (shown as an en dash) or anything with ``str``.
    fmt : str, optional
        Python format specification for numbers, e.g. ``".2f"``.
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != value:  # NaN
            return "–"
        return format(value, fmt or ".4g")
    if isinstance(value, int):
        return format(value, fmt or "d")
    return str(value)


def publish(name: str, value: Any, *, label: str | None = None, unit: str | None = None,
            fmt: str | None = None, note: str | None = None, headline: bool = False,
            display: bool = True):
    """Show a key result in the notebook and hand it to the report index.

    Parameters
    ----------
    name : str
        Identifier of the value, unique within the notebook (letters, digits, ``_``).
        Publishing the same name again replaces the earlier value.
    value : float, int, str, bool, mapping or pandas.DataFrame/Series
        The value. Numbers in SI or in the unit given by ``unit``; a DataFrame carries its
        units in its column names.
    label : str, optional
        Human-readable name shown in the notebook and the index (defaults to ``name``).
    unit : str, optional
        Unit of a scalar value, shown after it (e.g. ``"Hz"``, ``"m/s²"``).
    fmt : str, optional
        Format specification for numbers (e.g. ``".3f"``); default four significant digits.
    note : str, optional
        One sentence shown under the value in the index (e.g. what it is compared with).
    headline : bool
        Also list the value in the index's "At a glance" table at the top of the page.
    display : bool
        Also display the value in the running notebook (default True).

    Returns
    -------
    None
        Nothing, so that a call ending a cell does not display the value a second time.
    """
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise UsageError(f"publish: name {name!r} must be an identifier (letters, digits, _)")
    kind, payload = _encode(value)
    label = label or name
    if display:
        _display(kind, value, payload, label, unit, fmt, note)
    target = os.environ.get(PUBLISH_ENV)
    if target:
        path = Path(target)
        doc = read_published(path) if path.exists() else {"items": []}
        item = {"name": name, "label": label, "kind": kind, "value": payload,
                "unit": unit, "fmt": fmt, "note": note, "headline": bool(headline)}
        items = [it for it in doc.get("items", []) if it.get("name") != name]
        # keep publication order, but a re-published value stays where it first appeared
        old = [i for i, it in enumerate(doc.get("items", [])) if it.get("name") == name]
        items.insert(old[0] if old else len(items), item)
        doc["items"] = items
        write_json(path, doc)
    return None


def _display(kind, value, payload, label, unit, fmt, note) -> None:
    try:
        from IPython import get_ipython
        from IPython.display import Markdown, display
    except ImportError:  # pragma: no cover - IPython ships with ipykernel
        get_ipython = None
    in_kernel = get_ipython is not None and get_ipython() is not None
    if kind == "scalar":
        text = f"**{label}:** {format_value(payload, fmt)}" + (f" {unit}" if unit else "")
        if note:
            text += f" — {note}"
        if in_kernel:
            display(Markdown(text))
        else:
            print(text.replace("**", ""))
        return
    if in_kernel:
        import pandas as pd

        display(Markdown(f"**{label}**" + (f" — {note}" if note else "")))
        if kind == "mapping":
            frame = pd.DataFrame({"value": list(payload.values())}, index=list(payload))
        elif kind == "table":
            frame = value.to_frame() if isinstance(value, pd.Series) else value
        else:
            display(value)
            return
        # the same number formatting as the index, so notebook and index read alike
        display(frame.style.format(lambda v: format_value(_plain(v), fmt)))
    else:
        print(f"{label}:\n{value}")


def read_published(path: str | os.PathLike) -> dict:
    """Read a side file written by :func:`publish` (``{"items": [...]}``).

    Parameters
    ----------
    path : path-like
        The JSON side file.
    """
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    if not isinstance(doc, dict) or not isinstance(doc.get("items"), list):
        raise UsageError(f"{path}: not a pamident published-values file")
    return doc


def published_frame(item: Mapping):
    """Rebuild the pandas DataFrame of a published ``table`` item.

    Parameters
    ----------
    item : mapping
        One entry of the side file's ``items`` with ``kind == "table"``.
    """
    import pandas as pd

    v = item["value"]
    frame = pd.DataFrame(v["data"], columns=v["columns"], index=v["index"])
    frame.index.name = v.get("index_name")
    return frame

