"""The one UFF layer of the measured-data readers: datasets read through pyuff from a file
that is complete, and node coordinates from its datasets 15 or 2411.

Every problem is a :class:`models.modal.ModalDataError` naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..modal import ModalDataError

__all__ = ["UFF_SUFFIXES", "check_complete", "node_coordinates", "read_sets", "regular_file"]

UFF_SUFFIXES = (".uff", ".unv")
# datasets the readers use (15 and 2411 nodes, 55 modes, 58 functions) and those they may
# pass over, which carry no measurement (18 and 2420 coordinate systems, 82 trace lines,
# 151 header, 164 units, 2412 elements); any other block is an error with its number, as a
# damaged header (a blank line before the number, 55 changed to 56) reads as another type
USED = (15, 55, 58, 2411)
PASSED_OVER = (18, 82, 151, 164, 2412, 2420)


def regular_file(path):
    """``path`` is a regular file, or a ModalDataError: a folder named like a file (d.uff),
    a FIFO (whose read would wait for a writer forever) or a device is no measurement."""
    path = Path(path)
    if not path.exists():
        raise ModalDataError(f"{path}: cannot read (no such file)")
    if not path.is_file():
        what = "a folder" if path.is_dir() else "not a regular file (a FIFO or a device)"
        raise ModalDataError(f"{path}: {what}, expected a file")
    return path


def read_sets(path):
    """The datasets of a UFF file (complete, or an error naming it), as pyuff reads them."""
    import pyuff

    path = regular_file(path)
    if path.stat().st_size == 0:
        raise ModalDataError(f"{path}: empty file")
    blocks = check_complete(path)
    try:
        uff = pyuff.UFF(str(path))
        types = list(uff.get_set_types())
        sets = uff.read_sets() if types else []
    except Exception as exc:  # noqa: BLE001 - pyuff raises many kinds on foreign files
        raise ModalDataError(f"{path}: not a readable UFF file ({type(exc).__name__}: "
                             f"{exc})") from None
    if not types:
        raise ModalDataError(f"{path}: no UFF datasets found")
    sets = sets if isinstance(sets, list) else [sets]
    if len(sets) != blocks:
        raise ModalDataError(f"{path}: {blocks} blocks between -1 delimiters, but "
                             f"{len(sets)} datasets could be read from them")
    for i, s in enumerate(sets, 1):
        if s.get("type") not in USED + PASSED_OVER:
            raise ModalDataError(f"{path}: block {i} is not a dataset tvsid reads (its "
                                 f"number reads as {s.get('type')}; expected one of "
                                 f"{', '.join(map(str, USED + PASSED_OVER))}): a damaged "
                                 f"header?")
    return sets


def check_complete(path):
    """A UFF file is datasets each opened and closed by a tag ``    -1``: a file cut short
    (mid-dataset, or without its final ``-1``) is an error, never a shorter file (pyuff
    pairs the tags, reads the complete datasets and drops the rest without a word).  The
    tags are found by pyuff's own rule (``    -1`` then a line end, the end of the file,
    or blanks to column 80), so binary 58b data is delimited as pyuff reads it.  Returns
    the number of datasets (blocks between tags)."""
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
    return len(tags) // 2


def node_coordinates(sets, nodes, positions, path):
    """``(x, offsets)`` of each of ``nodes``: x (m) along the beam from ``positions``
    ({node: x}) when given, else from the datasets 15 (or 2411) among ``sets`` (a node
    without one is an error naming ``path``); ``offsets``: each node's y across the width
    (m) from the centreline, taken as the nodes' median y (where most sensors of a beam
    test sit), or None when no y is known or every node has the same (a test with every
    sensor on one line tells no twist)."""
    ys = {}
    if positions is not None:
        coords = {int(k): float(v) for k, v in positions.items()}
    else:
        coords = {}
        for i, s in enumerate(sets, 1):
            if s.get("type") in (15, 2411):
                try:
                    nums = np.asarray(s["node_nums"]).astype(int).tolist()
                    xs = np.asarray(s["x"], float).tolist()
                    yv = np.asarray(s.get("y", np.zeros(len(xs))), float).tolist()
                except (KeyError, TypeError, ValueError):
                    nums, xs, yv = [], None, None
                if xs is None or len(nums) != len(xs) or len(yv) != len(xs) or not (
                        np.all(np.isfinite(xs)) and np.all(np.isfinite(yv))):
                    raise ModalDataError(f"{path}: block {i} (dataset {s.get('type')}, node "
                                         f"coordinates) is damaged: node numbers and "
                                         f"coordinates do not pair, or are not finite")
                coords.update(zip(nums, xs, strict=True))
                ys.update(zip(nums, yv, strict=True))
    missing = [n for n in nodes if n not in coords]
    if missing:
        raise ModalDataError(f"{path}: node(s) {missing[:8]} have no coordinates (dataset 15 "
                             f"missing or incomplete; or pass positions={{node: x}})")
    x = np.array([coords[n] for n in nodes])
    if not ys or any(n not in ys for n in nodes):
        return x, None
    y = np.array([ys[n] for n in nodes])
    if np.ptp(y) == 0:
        return x, None
    return x, y - float(np.median(y))
