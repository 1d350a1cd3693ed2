"""Measured modal data in and out: UFF datasets 15 and 55 (through pyuff) and JSON.

UFF as acquisition and modal software write it: dataset 15 (or 2411) gives node numbers
and coordinates (x along the beam, m); one dataset 55 per mode gives the frequency (Hz)
in its header and values per node (``r1``..``r3`` translations x, y, z; ``r4``..``r6``
rotations).  The transverse component is taken (``component``, default 3: z).

JSON (DESIGN.md): ``{"frequencies_hz": [...], "positions": [...], "shapes": [[mode 1 at
each position], ...]}``; ``shapes`` may be left out (frequency-only data); optional
``frequency_std`` (Hz, per mode) and ``shape_std`` (per mode, relative to the largest
entry), the measurement's noise when it is known.

Every problem is a :class:`ModalDataError` naming the file.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from frames.files import atomic_write

from ..modal import ModalData, ModalDataError
from .uff import UFF_SUFFIXES, node_coordinates, read_sets, regular_file

__all__ = ["UFF_SUFFIXES", "read_beam", "read_json", "read_modal", "read_uff", "write_beam",
           "write_json", "write_modal", "write_uff"]

def read_modal(path, **options):
    """Read modal data from a UFF (``.uff``, ``.unv``) or JSON (``.json``) file.

    A UFF file of FRFs (dataset 58, no 55) is read by :func:`models.measured.frf.read_frf` and its
    modes extracted by :func:`models.measured.ema.extract_modes`; ``band`` and ``n_modes`` are
    passed on.  Ambient records (a UFF of time responses, dataset 58 function type 1, or a
    CSV) give the modes of :func:`models.measured.ambient.modes_from_records` in ``band``.
    """
    path = regular_file(path)
    suffix = path.suffix.lower()
    if suffix in UFF_SUFFIXES:
        return read_uff(path, **options)
    if suffix == ".json":
        return read_json(path)
    if suffix == ".csv":  # ambient acceleration records
        from .ambient import modes_from_records, read_records

        return modes_from_records(read_records(path), band=options.get("band"))
    raise ModalDataError(f"{path}: not a UFF (.uff, .unv), JSON (.json) or CSV (.csv) file")


def write_modal(modal, path):
    """Write modal data as UFF or JSON by the file's suffix, atomically."""
    path = Path(path)
    if path.suffix.lower() in UFF_SUFFIXES:
        return write_uff(modal, path)
    if path.suffix.lower() == ".json":
        return write_json(modal, path)
    raise ModalDataError(f"{path}: not a UFF (.uff, .unv) or JSON (.json) file name")


# -- JSON ---------------------------------------------------------------------------------
_ALL_NUMBERS = object()


def _not_a_number(x):
    """The first leaf of nested lists ``x`` that is no JSON number: a true/false (which
    numpy reads as 1/0), a string (which it parses: "4.8" would pass as 4.8), a null;
    else ``_ALL_NUMBERS``."""
    stack = [x]
    while stack:
        y = stack.pop()
        if isinstance(y, list):
            stack.extend(y)
        elif isinstance(y, bool) or not isinstance(y, int | float):
            return y
    return _ALL_NUMBERS


def _numbers(x, where, path, ndim):
    kind = "list" if ndim == 1 else "list of lists"
    if not isinstance(x, list):
        raise ModalDataError(f"{path}: '{where}' must be a {kind} of numbers, got "
                             f"{json.dumps(x)[:80]}")
    bad = _not_a_number(x)
    if bad is not _ALL_NUMBERS:
        raise ModalDataError(f"{path}: '{where}' must be numbers, got "
                             f"{json.dumps(bad)[:40]} in {json.dumps(x)[:80]}")
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise ModalDataError(f"{path}: '{where}' must be numbers, got {x!r:.80}") from None
    if a.ndim != ndim:
        kind = "list" if ndim == 1 else "list of lists"
        raise ModalDataError(f"{path}: '{where}' must be a {kind} of numbers")
    return a


def _parse(path, parse, kind):
    """Read and parse a text file; errors name the file."""
    regular_file(path)
    try:
        return parse(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModalDataError(f"{path}: cannot read ({exc.strerror})") from None
    except (ValueError, UnicodeDecodeError) as exc:  # TOMLDecodeError is a ValueError
        raise ModalDataError(f"{path}: not valid {kind} ({exc})") from None
    except RecursionError:
        raise ModalDataError(f"{path}: not {kind} modal data (nested too deeply to read)"
                             ) from None


def read_json(path):
    path = Path(path)
    data = _parse(path, json.loads, "JSON")
    if not isinstance(data, dict) or "frequencies_hz" not in data:
        raise ModalDataError(f"{path}: expected an object with 'frequencies_hz'")
    unknown = set(data) - {"frequencies_hz", "positions", "offsets", "shapes",
                           "damping_ratios", "frequency_std", "shape_std"}
    if unknown:
        raise ModalDataError(f"{path}: unknown keys {sorted(unknown)}")
    f = _numbers(data["frequencies_hz"], "frequencies_hz", path, 1)
    x = _numbers(data["positions"], "positions", path, 1) if "positions" in data else None
    shapes = None
    if "shapes" in data:
        if x is None:
            raise ModalDataError(f"{path}: 'shapes' given without 'positions'")
        s = _numbers(data["shapes"], "shapes", path, 2)
        if s.shape[0] != f.size:
            raise ModalDataError(f"{path}: {s.shape[0]} shapes for {f.size} frequencies")
        shapes = s.T
    z = (_numbers(data["damping_ratios"], "damping_ratios", path, 1)
         if "damping_ratios" in data else None)
    noise = {k: _numbers(data[k], k, path, 1) for k in ("frequency_std", "shape_std")
             if k in data}
    if "shape_std" in noise and shapes is None:
        raise ModalDataError(f"{path}: 'shape_std' given without 'shapes'")
    y = None
    if "offsets" in data:
        if x is None:
            raise ModalDataError(f"{path}: 'offsets' given without 'positions'")
        y = _numbers(data["offsets"], "offsets", path, 1)
    return ModalData(f, shapes, x, z, source=str(path), offsets=y, **noise)


def write_json(modal, path):
    atomic_write(path, lambda tmp: Path(tmp).write_text(json.dumps(modal.to_dict(), indent=1)),
                 error=ModalDataError)


# -- UFF ----------------------------------------------------------------------------------
def read_uff(path, *, component=3, positions=None, band=None, n_modes=None):
    """Modal data from UFF datasets 55, positions from dataset 15 (or 2411).

    A file with FRFs (dataset 58) and no dataset 55 gives the modes extracted from its FRFs
    (in ``band``, ``n_modes`` of them; see :func:`models.measured.ema.extract`).

    Parameters
    ----------
    component : int
        Which value per node is the beam's transverse deflection: 1, 2, 3 (x, y, z); for
        FRFs, the response direction kept.
    positions : dict, optional
        ``{node number: x in m}`` for files without node coordinates.
    """
    path = Path(path)
    sets = read_sets(path)
    modes = [s for s in sets if s.get("type") == 55]
    if not modes and any(s.get("type") == 58 and int(s.get("func_type", -1)) == 1
                         for s in sets):  # time responses: an ambient record
        from .ambient import modes_from_records, read_records

        return modes_from_records(read_records([path]), band=band)
    if not modes and any(s.get("type") == 58 for s in sets):
        from .ema import extract_modes
        from .frf import frfs_of_sets

        frfs = frfs_of_sets([(path, sets)], direction=component, positions=positions)
        return extract_modes(frfs, band, n_modes)
    if not modes:
        raise ModalDataError(f"{path}: no dataset 55 (mode shapes) in the file")
    frf = sum(s.get("type") == 58 for s in sets)
    if frf:
        raise ModalDataError(f"{path}: holds {len(modes)} mode shapes (dataset 55) and {frf} "
                             f"functions (dataset 58); give modes or FRFs, one kind per file")
    if not 1 <= component <= 6:
        raise ModalDataError(f"{path}: component must be 1..6, got {component}")
    freqs, damping, columns, nodes0 = [], [], [], None
    for i, s in enumerate(modes, 1):
        key = f"r{component}"
        if key not in s:
            raise ModalDataError(f"{path}: dataset 55 #{i} has {s.get('n_data_per_node')} "
                                 f"values per node, no component {component}")
        nodes = tuple(int(n) for n in np.asarray(s["node_nums"]).astype(int))
        if nodes0 is None:
            nodes0 = nodes
        elif set(nodes) != set(nodes0):
            raise ModalDataError(f"{path}: dataset 55 #{i} has other nodes than #1")
        column = np.asarray(s[key])
        if column.size != len(nodes) or len(set(nodes)) != len(nodes):
            raise ModalDataError(f"{path}: dataset 55 #{i} has {column.size} values of "
                                 f"component {component} for {len(nodes)} node numbers "
                                 f"({len(set(nodes))} distinct): its values-per-node field "
                                 f"({s.get('n_data_per_node')}) does not match its records")
        values = dict(zip(nodes, column, strict=True))
        if s.get("analysis_type") == 3 and "eig" in s:  # complex eigenvalue modes
            lam = complex(s["eig"])
            freqs.append(abs(lam) / (2 * math.pi))
            damping.append(-lam.real / abs(lam) if abs(lam) else 0.0)
            col = np.array([values[n] for n in nodes0], dtype=complex)
            k = np.argmax(abs(col))  # rotate to real: the largest entry's phase to 0
            col = (col * np.exp(-1j * np.angle(col[k]))).real
        else:
            freqs.append(float(s.get("freq", float("nan"))))
            damping.append(float(s.get("modal_damp_vis", 0.0) or 0.0))
            col = np.real(np.array([values[n] for n in nodes0]))
        columns.append(col)
    x, y = node_coordinates(sets, nodes0, positions, path)
    order = np.argsort(x, kind="stable")
    shapes = np.column_stack(columns)[order]
    z = np.array(damping)
    return ModalData(np.array(freqs), shapes, x[order], z if np.any(z > 0) else None,
                     source=str(path), offsets=None if y is None else y[order])


def write_uff(modal, path, *, node_numbers=None):
    """Write datasets 15 (the nodes at x along the beam, y their offsets across it) and 55
    (one per mode, deflection as z)."""
    import pyuff

    if modal.shapes is None or modal.positions is None:
        raise ModalDataError(f"{path}: UFF needs mode shapes and positions; write JSON for "
                             f"frequency-only data")
    nodes = (np.arange(1, modal.positions.size + 1) if node_numbers is None
             else np.asarray(node_numbers, dtype=int))
    zeros = np.zeros(nodes.size)
    sets = [pyuff.prepare_15(node_nums=nodes, def_cs=np.ones(nodes.size, int),
                             disp_cs=np.ones(nodes.size, int), color=np.ones(nodes.size, int),
                             x=modal.positions, y=zeros if modal.offsets is None else
                             modal.offsets, z=zeros, return_full_dict=True)]
    for j in range(modal.n_modes):
        damp = 0.0 if modal.damping_ratios is None else float(modal.damping_ratios[j])
        ds = pyuff.prepare_55(
            id1="tvsid modal data", id2=modal.source[:80], id3="NONE", id4="NONE", id5="NONE",
            model_type=1, analysis_type=2, data_ch=2, spec_data_type=8, data_type=2,
            n_data_per_node=3, r1=zeros, r2=zeros, r3=modal.shapes[:, j], load_case=1,
            mode_n=j + 1, freq=float(modal.frequencies_hz[j]), modal_m=0.0,
            modal_damp_vis=damp, modal_damp_his=0.0, node_nums=nodes,
            return_full_dict=True)
        for key in ("r4", "r5", "r6"):  # pyuff writes 6 values per node if these exist
            ds.pop(key, None)
        sets.append(ds)

    def write(tmp):
        pyuff.UFF(tmp).write_sets(sets, mode="overwrite")

    atomic_write(path, write, error=ModalDataError)


BEAM_KEYS = {"length", "width", "height", "youngs_modulus", "density", "poisson_ratio",
             "left", "right", "axial_load", "attachments", "segments"}
UNITS = {"length": "m", "width": "m", "height": "m", "youngs_modulus": "Pa",
         "density": "kg/m^3", "poisson_ratio": "dimensionless", "axial_load": "N, tension +"}
# the tables a beam spec may hold beside its numbers: point attachments and segments, each
# key in SI (what a calibration writes: a support made a spring)
PARTS = {"attachments": ({"position": "m", "mass": "kg", "rotary_inertia": "kg m^2",
                          "translational": "N/m", "rotational": "N m/rad"}, {"position"}),
         "segments": ({"start": "m", "end": "m", "stiffness_factor": "dimensionless",
                       "mass_factor": "dimensionless"}, {"start", "end"})}


def read_beam(path):
    """A :class:`models.beam.Beam` from a TOML beam spec (DESIGN.md, SI units); its
    optional ``[[beam.attachments]]`` and ``[[beam.segments]]`` tables (a calibrated
    beam's support springs) and ``axial_load``.  A ``[calibration]`` table (where a
    calibration came from) is the file's record and is not read into the beam."""
    import tomllib

    from ..beam import Attachment, Beam, Segment

    path = Path(path)
    data = _parse(path, tomllib.loads, "TOML")
    spec = data.get("beam")
    if not isinstance(spec, dict):
        raise ModalDataError(f"{path}: expected a [beam] table")
    if "calibration" in data and not isinstance(data["calibration"], dict):
        raise ModalDataError(f"{path}: calibration must be a table ([calibration])")
    unknown = set(spec) - BEAM_KEYS
    if unknown:
        raise ModalDataError(f"{path}: unknown [beam] keys {sorted(unknown)}; expected some of "
                             f"{sorted(BEAM_KEYS)}")
    missing = {"length", "width", "height", "youngs_modulus", "density"} - set(spec)
    if missing:
        raise ModalDataError(f"{path}: [beam] lacks {sorted(missing)}")
    spec = dict(spec)
    parts = {name: _parts(path, name, spec.pop(name, [])) for name in PARTS}
    for key, value in spec.items():
        if key in ("left", "right"):
            if not isinstance(value, str):
                raise ModalDataError(f"{path}: [beam] {key} must be a string (an end "
                                     f"condition), got {json.dumps(value, default=str)}")
        elif isinstance(value, bool) or not isinstance(value, int | float):
            raise ModalDataError(f"{path}: [beam] {key} must be a number ({UNITS[key]}), got "
                                 f"{json.dumps(value, default=str)}")
    try:
        beam = Beam(**spec, attachments=tuple(Attachment(**a) for a in parts["attachments"]),
                    segments=tuple(Segment(**g) for g in parts["segments"]))
    except (TypeError, ValueError) as exc:
        raise ModalDataError(f"{path}: {exc}") from None
    return beam


def _parts(path, name, tables):
    """The ``[[beam.NAME]]`` tables checked: known keys, numbers, the required ones."""
    keys, required = PARTS[name]
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise ModalDataError(f"{path}: [beam] {name} must be tables ([[beam.{name}]])")
    for i, t in enumerate(tables, 1):
        where = f"{path}: [[beam.{name}]] number {i}"
        if set(t) - set(keys):
            raise ModalDataError(f"{where}: unknown keys {sorted(set(t) - set(keys))}; "
                                 f"expected some of {sorted(keys)}")
        if required - set(t):
            raise ModalDataError(f"{where}: lacks {sorted(required - set(t))}")
        for k, v in t.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ModalDataError(f"{where}: {k} must be a finite number ({keys[k]}), got "
                                     f"{json.dumps(v, default=str)}")
    return tables


def write_beam(beam, path, *, calibration=None):
    """Write ``beam`` as a TOML beam spec that :func:`read_beam` reads back (its
    attachments and segments as tables), atomically; ``calibration``: a flat dict of
    where the values came from (strings and numbers; nested dicts as sub-tables),
    written as the ``[calibration]`` table."""
    lines = ["# a beam spec (SI units), written by tvsid", "[beam]"]
    for key in ("length", "width", "height", "youngs_modulus", "density", "poisson_ratio"):
        lines.append(f"{key} = {_toml(getattr(beam, key))}")
    lines += [f"left = {_toml(beam.left)}", f"right = {_toml(beam.right)}"]
    if beam.axial_load:
        lines.append(f"axial_load = {_toml(beam.axial_load)}")
    for name, items in (("attachments", beam.attachments), ("segments", beam.segments)):
        for item in items:
            lines += ["", f"[[beam.{name}]]"]
            lines += [f"{k} = {_toml(getattr(item, k))}" for k in PARTS[name][0]
                      if k in PARTS[name][1] or getattr(item, k) != (
                          1.0 if k.endswith("factor") else 0.0)]
    if calibration:
        lines += ["", *_table("calibration", calibration)]

    def write(tmp):
        Path(tmp).write_text("\n".join(lines) + "\n", encoding="utf-8")

    atomic_write(Path(path), write, error=ModalDataError)


def _table(name, data):
    flat = [f"{_key(k)} = {_toml(v)}" for k, v in data.items() if not isinstance(v, dict)]
    out = [f"[{name}]", *flat]
    for k, v in data.items():
        if isinstance(v, dict):
            out += ["", *_table(f"{name}.{_key(k)}", v)]
    return out


def _key(k):
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _toml(v):
    """A TOML value: a float as Python writes it (valid TOML), a string JSON-quoted (a
    TOML basic string), a bool, a list of these."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        if not math.isfinite(v):
            raise ModalDataError(f"cannot write the non-finite number {v!r} to a beam spec")
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if v is None:
        raise ModalDataError("cannot write None to a beam spec (TOML has no null)")
    return json.dumps(str(v))
