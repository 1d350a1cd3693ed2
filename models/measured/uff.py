"""The one UFF layer of the measured-data readers: datasets read through pyuff from a file
that is complete, and node coordinates from its datasets 15 or 2411.

Every problem is a :class:`models.modal.ModalDataError` naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..modal import ModalDataError

__all__ = ["UFF_SUFFIXES", "check_complete", "node_positions", "read_sets"]

UFF_SUFFIXES = (".uff", ".unv")


def read_sets(path):
    """The datasets of a UFF file (complete, or an error naming it), as pyuff reads them."""
    import pyuff

    path = Path(path)
    if not path.exists():
        raise ModalDataError(f"{path}: cannot read (no such file)")
    if path.stat().st_size == 0:
        raise ModalDataError(f"{path}: empty file")
    check_complete(path)
    try:
        uff = pyuff.UFF(str(path))
        types = list(uff.get_set_types())
        sets = uff.read_sets() if types else []
    except Exception as exc:  # noqa: BLE001 - pyuff raises many kinds on foreign files
        raise ModalDataError(f"{path}: not a readable UFF file ({type(exc).__name__}: "
                             f"{exc})") from None
    if not types:
        raise ModalDataError(f"{path}: no UFF datasets found")
    return sets if isinstance(sets, list) else [sets]


def check_complete(path):
    """A UFF file is datasets each opened and closed by a tag ``    -1``: a file cut short
    (mid-dataset, or without its final ``-1``) is an error, never a shorter file (pyuff
    pairs the tags, reads the complete datasets and drops the rest without a word).  The
    tags are found by pyuff's own rule (``    -1`` then a line end, the end of the file,
    or blanks to column 80), so binary 58b data is delimited as pyuff reads it."""
    data = Path(path).read_bytes()
    tags, at = [], data.find(b"    -1")
    while at != -1:
        after = data[at + 6:at + 80]
        if at + 6 == len(data) or data[at + 6] in (10, 13) or (
                len(after) == 74 and after == b" " * 74):
            tags.append(at)
        at = data.find(b"    -1", at + 1)
    if len(tags) % 2 or (tags and data[tags[-1] + 6:].strip()):
        raise ModalDataError(f"{path}: the file ends inside a dataset (cut short?): it holds "
                             f"{len(tags) // 2} complete datasets and the start of another")


def node_positions(sets, nodes, positions, path):
    """x (m) of each of ``nodes``: from ``positions`` ({node: x}) when given, else from the
    datasets 15 (or 2411) among ``sets``; a node without one is an error naming ``path``."""
    if positions is not None:
        coords = {int(k): float(v) for k, v in positions.items()}
    else:
        coords = {}
        for s in sets:
            if s.get("type") in (15, 2411):
                coords.update(zip(np.asarray(s["node_nums"]).astype(int).tolist(),
                                  np.asarray(s["x"], float).tolist(), strict=True))
    missing = [n for n in nodes if n not in coords]
    if missing:
        raise ModalDataError(f"{path}: node(s) {missing[:8]} have no coordinates (dataset 15 "
                             f"missing or incomplete; or pass positions={{node: x}})")
    return np.array([coords[n] for n in nodes])
