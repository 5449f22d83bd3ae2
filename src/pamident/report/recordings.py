"""A researcher's recordings folder: files named by role, their channel maps, the checks.

``pamident report --recordings DIR`` (:func:`pamident.report.runner.build_report`) reads a
folder of recordings (docs/report.md#recordings-folder)::

    pam_forces.*              muscle force tests (Fig. 3, 4; the muscle of every model)
    passive_forces.*          passive force loop (Fig. 2; the passive parts of the model)
    CLASS_CONTROLLER.*        one run per excitation class and controller (Fig. 14, 15),
                              e.g. EM5_atmega328p.csv, EM3_passive.tdms
    map.json                  optional: channel names and units per file

in any format the readers take (:data:`pamident.io.recordings.FORMATS`). ``map.json`` maps
a file's stem (``EM5_atmega328p``), its name, or ``"*"`` (every file) to the keyword
arguments of the readers (:func:`pamident.io.recordings.load_table`): ``map``
(``{COLUMN: CHANNEL}``), ``units`` (``{NAME: unit}``), ``group``, ``variable``,
``columns``. A role without a file is simulated, and every page says so.

:func:`scan_recordings` finds the files, checks each one once
(:func:`pamident.report.measured.check_file`: readable, and for a run long enough, fast
enough and excited in its class's band) and returns a :class:`RecordingSet`;
:meth:`RecordingSet.parameters` turns it into the parameters of one notebook, following
the roles its parameters cell declares in its metadata (``pamident.recordings``: parameter
name → role, see :data:`PARAMETER_ROLES`). The runner injects them after the parameters
cell, as papermill does [1]_.

References
----------
.. [1] papermill — parameterizing and executing Jupyter notebooks,
   https://papermill.readthedocs.io (the ``injected-parameters`` cell).
"""

from __future__ import annotations

import ast
import json
import os
import pprint
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pamident.errors import PamidentError, UsageError

__all__ = ["FORCE_ROLES", "MAP_FILE", "READER_OPTIONS", "PARAMETER_ROLES", "RecordingFile",
           "RecordingSet", "read_map_file", "scan_recordings", "parameters_cell",
           "declared_parameters", "inject_parameters"]

#: The two force-test roles (file stems).
FORCE_ROLES = ("pam_forces", "passive_forces")
#: Name of the optional channel-map file of a recordings folder.
MAP_FILE = "map.json"
#: Keys a ``map.json`` entry may hold: the readers' keyword arguments.
READER_OPTIONS = ("map", "units", "group", "variable", "columns")
#: What a notebook parameter can stand for (the values of the ``pamident.recordings``
#: metadata of a parameters cell): ``ROLE`` the file's path, ``ROLE.channels`` its reader
#: options, ``ROLE.recorded`` True, ``ROLE.truth`` None (a recording has no ground truth),
#: for ROLE one of :data:`FORCE_ROLES`; ``records`` every run as ``{class: {controller:
#: {"path": ..., reader options}}}``; ``classes`` and ``controllers`` the notebook's own
#: list extended by the recorded ones.
PARAMETER_ROLES = (*(f"{r}{s}" for r in FORCE_ROLES
                      for s in ("", ".channels", ".recorded", ".truth")),
                   "records", "classes", "controllers")

_RUN_NAME = re.compile(r"^(EM[0-9])_([A-Za-z0-9]+)$", re.IGNORECASE)


@dataclass
class RecordingFile:
    """One file of a recordings folder and what the checks found.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    role : str
        ``pam_forces``, ``passive_forces`` or ``CLASS_CONTROLLER``.
    sha256 : str
        Hex digest of its bytes.
    options : dict
        Reader keyword arguments from ``map.json``.
    cls : str or None
        Excitation class of a run.
    controller : str or None
        Controller profile of a run.
    usable : bool
        Whether the figures can use it.
    check : str
        One line: what was read, or why it cannot be used.
    """

    path: Path
    role: str
    sha256: str
    options: dict = field(default_factory=dict)
    cls: str | None = None
    controller: str | None = None
    usable: bool = True
    check: str = ""

    def spec(self) -> dict:
        """``{"path": ..., reader options}``: how a notebook reads the file."""
        return {"path": str(self.path.resolve()), **self.options}

    def to_dict(self) -> dict:
        """JSON-ready: ``file``, ``role``, ``class``, ``controller``, ``sha256``,
        ``usable``, ``check``."""
        return {"file": self.path.name, "role": self.role, "class": self.cls,
                "controller": self.controller, "sha256": self.sha256,
                "usable": bool(self.usable), "check": self.check}


@dataclass
class RecordingSet:
    """The files of a recordings folder, by role.

    Parameters
    ----------
    folder : pathlib.Path
        The folder.
    files : list of RecordingFile
        Every file with a role, in name order.
    ignored : list of str
        One line per file that has no role (named so the user sees a typo).
    """

    folder: Path
    files: list[RecordingFile]
    ignored: list[str] = field(default_factory=list)

    def role(self, name: str) -> RecordingFile | None:
        """The usable file of a role, or None."""
        return next((f for f in self.files if f.role == name and f.usable), None)

    def runs(self) -> list[RecordingFile]:
        """Every run file (usable or not: the notebooks say why one is not used)."""
        return [f for f in self.files if f.cls is not None]

    def unusable(self) -> list[RecordingFile]:
        """The files the figures cannot use."""
        return [f for f in self.files if not f.usable]

    def to_dict(self) -> list[dict]:
        """JSON-ready list, one entry per file (:meth:`RecordingFile.to_dict`)."""
        return [f.to_dict() for f in self.files]

    def _value(self, role: str, default: Any) -> Any:
        base, _, part = role.partition(".")
        if base in FORCE_ROLES:
            f = self.role(base)
            if f is None:
                return _KEEP
            return {"": str(f.path.resolve()), "channels": dict(f.options), "recorded": True,
                    "truth": None}[part]
        if role == "records":
            out: dict = {}
            for f in self.runs():
                out.setdefault(f.cls, {})[f.controller] = f.spec()
            return out
        if role in ("classes", "controllers"):
            attr = "cls" if role == "classes" else "controller"
            have = list(default) if isinstance(default, (list, tuple)) else []
            extra = [getattr(f, attr) for f in self.runs() if f.usable]
            merged = list(dict.fromkeys([*have, *extra]))
            return merged if merged != have else _KEEP
        raise UsageError(f"unknown recording role {role!r}; roles are {', '.join(PARAMETER_ROLES)}")

    def parameters(self, nb) -> dict:
        """The parameters the recordings give one notebook.

        Parameters
        ----------
        nb : nbformat.NotebookNode
            The notebook; its parameters cell's metadata ``pamident.recordings`` maps
            parameter names to roles (:data:`PARAMETER_ROLES`).

        Returns
        -------
        dict
            ``{NAME: value}`` for every declared parameter the recordings change.
        """
        cell = parameters_cell(nb)
        if cell is None:
            return {}
        roles = cell.metadata.get("pamident", {}).get("recordings", {})
        defaults = _literal_assignments(cell.source)
        out = {}
        for name, role in roles.items():
            value = self._value(str(role), defaults.get(name))
            if value is not _KEEP:
                out[name] = value
        return out


_KEEP = object()


def _literal_assignments(source: str) -> dict:
    """``NAME = literal`` assignments of a parameters cell (other values are skipped)."""
    out: dict[str, Any] = {}
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return out
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            try:
                out[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                continue
    return out


def parameters_cell(nb):
    """The notebook's cell tagged ``parameters`` (None if it has none).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook.
    """
    return next((c for c in nb.cells if c.cell_type == "code"
                 and "parameters" in c.metadata.get("tags", [])), None)


def declared_parameters(nb) -> dict:
    """``{NAME: default}`` of the literal assignments of the notebook's parameters cell.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook.
    """
    cell = parameters_cell(nb)
    return {} if cell is None else _literal_assignments(cell.source)


def inject_parameters(nb, values: Mapping[str, Any]) -> bool:
    """Insert an ``injected-parameters`` cell after the parameters cell, as papermill does.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The notebook (changed in place; the file on disk is not).
    values : mapping
        ``{NAME: value}``; values must be Python literals (``repr`` round-trips).

    Returns
    -------
    bool
        Whether a cell was inserted (False for no values or no parameters cell).
    """
    import nbformat

    cell = parameters_cell(nb)
    if cell is None or not values:
        return False
    lines = ["# Parameters injected by pamident report"]
    for name, value in values.items():
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", str(name)):
            raise UsageError(f"parameter name {name!r} is not an identifier")
        text = pprint.pformat(value, width=96, sort_dicts=False)
        try:
            if ast.literal_eval(text) != value:
                raise ValueError
        except (ValueError, SyntaxError):
            raise UsageError(f"parameter {name}: {type(value).__name__} is not a Python "
                             "literal") from None
        lines.append(f"{name} = " + text.replace("\n", "\n" + " " * (len(name) + 3)))
    new = nbformat.v4.new_code_cell("\n".join(lines))
    new.metadata["tags"] = ["injected-parameters"]
    nb.cells.insert(nb.cells.index(cell) + 1, new)
    return True


def read_map_file(path: str | os.PathLike) -> dict[str, dict]:
    """Read and validate a recordings folder's ``map.json``.

    Parameters
    ----------
    path : path-like
        The file: ``{KEY: {"map": {COLUMN: CHANNEL}, "units": {NAME: unit}, "group": ...,
        "variable": ..., "columns": [...]}}``, KEY a file stem, a file name or ``"*"``.

    Returns
    -------
    dict
        ``{KEY: reader options}``.

    Raises
    ------
    UsageError
        With one line: not JSON, not an object, an unknown key, a map or unit the readers
        refuse.
    """
    from pamident.io.channels import ChannelMap

    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"{path}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(doc, dict):
        raise UsageError(f"{path}: must be an object {{file stem: {{\"map\": ..., \"units\": ...}}}}")
    out = {}
    for key, entry in doc.items():
        where = f"{path.name}[{key!r}]"
        if not isinstance(entry, dict):
            raise UsageError(f"{where}: must be an object with {', '.join(READER_OPTIONS)}")
        unknown = sorted(set(entry) - set(READER_OPTIONS))
        if unknown:
            raise UsageError(f"{where}: unknown key {unknown[0]!r}; keys are "
                             f"{', '.join(READER_OPTIONS)}")
        for part in ("map", "units"):
            if part in entry and not (isinstance(entry[part], dict)
                                      and all(isinstance(v, str) for v in entry[part].values())):
                raise UsageError(f"{where}: {part} must map names to text")
        if "columns" in entry and not (isinstance(entry["columns"], list)
                                       and all(isinstance(c, str) for c in entry["columns"])):
            raise UsageError(f"{where}: columns must be a list of names")
        try:
            ChannelMap(entry.get("map", {}), entry.get("units", {}))
        except UsageError as exc:
            raise UsageError(f"{where}: {exc}") from None
        out[str(key)] = dict(entry)
    return out


def _role_of(path: Path) -> tuple[str, str | None, str | None] | str:
    """(role, class, controller) of a file name, or the line saying why it has none."""
    from pamident.io.recordings import FORMATS
    from pamident.seat.controller import PROFILES
    from pamident.signals.iso7096 import CLASSES

    if path.suffix.lower() not in FORMATS:
        return f"{path.name}: not a recording pamident reads ({', '.join(FORMATS)})"
    stem = path.stem
    if stem.lower() in FORCE_ROLES:
        return stem.lower(), None, None
    m = _RUN_NAME.match(stem)
    if not m:
        return (f"{path.name}: no role (name it pam_forces.*, passive_forces.* or "
                "CLASS_CONTROLLER.*, e.g. EM5_atmega328p.csv)")
    cls, ctrl = m.group(1).upper(), m.group(2).lower()
    if cls not in CLASSES:
        return f"{path.name}: {cls} is not an ISO 7096 class ({', '.join(CLASSES)})"
    if ctrl not in PROFILES:
        return f"{path.name}: {ctrl!r} is not a controller ({', '.join(PROFILES)})"
    return f"{cls}_{ctrl}", cls, ctrl


def _options_for(maps: Mapping[str, dict], path: Path, role: str) -> dict:
    out: dict = {}
    for key in ("*", role, path.stem, path.name):
        for k, v in maps.get(key, {}).items():
            out[k] = {**out.get(k, {}), **v} if isinstance(v, dict) else v
    return out


def scan_recordings(folder: str | os.PathLike, *, check: bool = True) -> RecordingSet:
    """Find the recordings of a folder by role, with their channel maps, and check them.

    Parameters
    ----------
    folder : path-like
        The recordings folder (see the module docstring).
    check : bool
        Read each file once (:func:`pamident.report.measured.check_file`) and mark the
        ones the figures cannot use; False only names them.

    Returns
    -------
    RecordingSet

    Raises
    ------
    UsageError
        No such folder, a bad ``map.json``, a ``map.json`` entry naming no file, two
        files for one role.
    """
    from pamident.report.measured import check_file
    from pamident.results import sha256_of

    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"--recordings {folder}: no such folder")
    maps = read_map_file(folder / MAP_FILE) if (folder / MAP_FILE).is_file() else {}
    files: list[RecordingFile] = []
    ignored: list[str] = []
    for path in sorted(p for p in folder.iterdir() if p.is_file()):
        if path.name == MAP_FILE or path.name.startswith("."):
            continue
        role = _role_of(path)
        if isinstance(role, str):
            ignored.append(role)
            continue
        name, cls, ctrl = role
        twin = next((f for f in files if f.role == name), None)
        if twin is not None:
            raise UsageError(f"{folder}: two files for {name}: {twin.path.name} and {path.name} "
                             "(keep one)")
        files.append(RecordingFile(path, name, sha256_of(path), _options_for(maps, path, name),
                                   cls, ctrl))
    known = {"*"} | {f.role for f in files} | {f.path.stem for f in files} | \
            {f.path.name for f in files}
    stray = [k for k in maps if k not in known]
    if stray:
        raise UsageError(f"{folder / MAP_FILE}: {stray[0]!r} names no recording of the folder "
                         f"(recordings: {', '.join(f.path.name for f in files) or 'none'})")
    if check:
        for f in files:
            try:
                f.check = check_file(f.path, f.role, f.options)
            except PamidentError as exc:
                msg = str(exc).replace(str(f.path), f.path.name)
                f.usable, f.check = False, msg if f.path.name in msg else f"{f.path.name}: {msg}"
    return RecordingSet(folder, files, ignored)
