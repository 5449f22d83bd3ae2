"""Synthetic data files and their ground truth: ``<stem>.csv`` beside ``<stem>.truth.json``.

Every synthetic data set pamident ships (muscle force tests, the passive loop) is written
with the ground truth that produced it — every parameter, the seed and the call — so a fit
of the file can be checked against what it should recover. :func:`write_with_truth` writes
both files atomically and byte for byte reproducibly; :func:`truth_path_for` names the
truth file of a data file.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from contextlib import ExitStack
from pathlib import Path

from pamident.errors import UsageError

__all__ = ["truth_path_for", "write_with_truth"]


def truth_path_for(path: str | os.PathLike) -> Path:
    """``<stem>.truth.json`` beside ``path``.

    Parameters
    ----------
    path : path-like
        The data file.
    """
    path = Path(path)
    return path.with_name(path.stem + ".truth.json")


def write_with_truth(path: str | os.PathLike, frame, truth: Mapping, meta: Mapping,
                     float_format: str = "%.6g") -> tuple[Path, Path]:
    """Write a synthetic table and its ground truth, both or neither, byte-for-byte reproducible.

    Parameters
    ----------
    path : path-like
        Destination CSV; the truth goes to ``<stem>.truth.json`` beside it.
    frame : pandas.DataFrame
        The table.
    truth : mapping
        Ground truth (JSON-serialisable; numpy values allowed).
    meta : mapping
        ``# key: value`` header of the CSV.
    float_format : str
        printf format of the numbers (fixed, so the bytes depend only on the data).

    Returns
    -------
    (csv_path, truth_path) : tuple of Path
    """
    from pamident.io import csvio, outputs

    path = Path(path)
    truth_path = truth_path_for(path)
    if truth_path == path:
        raise UsageError(f"{path}: the data file cannot be named like its truth file")
    # Both files are written to temporaries and moved into place only when both succeeded.
    with ExitStack() as stack:
        tmp_csv = stack.enter_context(outputs.atomic_path(path))
        tmp_json = stack.enter_context(outputs.atomic_path(truth_path))
        csvio.write_commented_csv(tmp_csv, frame, meta, float_format=float_format)
        outputs.write_json(tmp_json, truth)
    return path, truth_path
