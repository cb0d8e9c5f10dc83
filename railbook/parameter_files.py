"""Parameter files: TOML files of tracks and vehicles, read into :mod:`railbook.parameters`.

Every numeric value in a file is a table ``{ value, unit, source }`` (optional keys:
``note``, and ``outside_plausible_range = true``). The loader

- converts the value to the SI unit the field is declared with (:mod:`railbook.base.units`:
  any unit of the right dimension; a unit equal to the stored one is taken as it is);
- requires a non-empty text source for every value and rejects unknown keys;
- checks signs and ranges, and refuses fields that the track's topology does not use;
- refuses values outside the field's plausible range (about a decade around real tracks
  and vehicles), where a unit mistake or a missed per-rail / per-wheel rule is the likely
  cause, unless the value's table says ``outside_plausible_range = true``;
- reads UTF-8 only (a UTF-8 byte-order mark is allowed) and says so for any other encoding.

What each field means, its unit, its per-rail or per-wheel rule and its plausible range are
declared once in :mod:`railbook.parameters`; ``railbook new track|vehicle|line NAME`` writes an
annotated template from those declarations (:func:`railbook.templates.template`).

**Names and paths.** ``load_track(x)`` / ``load_vehicle(x)``: an object is returned as it
is; a ``pathlib.Path`` (any ``os.PathLike``) is a path; a string is a path if it contains
``/`` or ``\\`` or ends with ``.toml``, and otherwise the name of a bundled set (the file
stem under ``data/tracks/`` or ``data/vehicles/``). A bare name never looks at the current
folder, so a file or folder called ``ballast`` there cannot shadow the bundled set: to read
a file named like that, write ``./ballast``.
"""

from __future__ import annotations

import codecs
import functools
import os
import sys
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .base.fields import RULE_TEXT, ParameterError, Quantity, quantities, rule_ok, short
from .base.resources import data_dir
from .base.units import PLAUSIBILITY_OPT_OUT, allowed_units, check_plausible, to_si
from .line import SUPPORT_FIELDS, GradedZone, Line, Segment
from .parameters import VEHICLE_OPTIONAL, Rail, RailJoint, Slab, Track, Vehicle

TRACK_DIR = data_dir() / "tracks"
VEHICLE_DIR = data_dir() / "vehicles"
#: deepest nesting of tables and arrays a parameter file may have (a bound against
#: pathological files; real files nest three levels)
MAX_NESTING = 8


def _read_toml(path: Path) -> dict:
    """The TOML table of a UTF-8 file; ParameterError naming the file for anything else."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"{path}: the file cannot be read ({exc.strerror or exc})") from None
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8) :]
    elif data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise ParameterError(
            f"{path}: the file is UTF-16 (or UTF-32) text (it starts with a byte-order mark); "
            "parameter files must be UTF-8: save it again as UTF-8"
        )
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise ParameterError(
            f"{path}: the file contains NUL bytes (line {line}): it is not UTF-8 text (UTF-16 "
            "without a byte-order mark, or not a text file?); parameter files must be UTF-8"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ParameterError(
            f"{path}: the file is not UTF-8 text: byte 0x{data[exc.start]:02x} on line {line} "
            "cannot be decoded; parameter files must be UTF-8 (Latin-1 or Windows-1252? save it "
            "again as UTF-8)"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ParameterError(
            f"{path}: its tables or arrays are nested too deeply to be read; a parameter file "
            f"nests at most {MAX_NESTING} levels"
        ) from None


def _take_values(table, specs: dict, where: str, plain: tuple) -> tuple[dict, dict]:  # noqa: C901
    """Split a TOML table into SI field values and their sources, checking keys, types,
    units and plausibility (signs and ranges are left to the dataclass)."""
    values, sources = {}, {}
    for key, entry in table.items():
        if key in plain:
            if not isinstance(entry, str):
                raise ParameterError(
                    f"{where}: field '{key}' = {short(entry)} is not allowed; "
                    f'it must be a text string ({key} = "...")'
                )
            values[key] = entry
            continue
        if key not in specs:
            allowed = ", ".join(sorted(set(specs) | set(plain)))
            raise ParameterError(
                f"{where}: unknown field '{key}' = {short(entry)}; allowed fields: {allowed}"
            )
        spec = specs[key]
        if not isinstance(entry, dict):
            raise ParameterError(
                f"{where}: field '{key}' = {short(entry)} is not allowed; it must be a table "
                f'{{ value = ..., unit = "{spec.unit}", source = "..." }}'
            )
        extra = set(entry) - {"value", "unit", "source", "note", PLAUSIBILITY_OPT_OUT}
        if extra:
            raise ParameterError(
                f"{where}: field '{key}' has unknown keys {sorted(extra)}; allowed: value, unit, "
                f"source, note, {PLAUSIBILITY_OPT_OUT}"
            )
        if "value" not in entry:
            raise ParameterError(f"{where}: field '{key}' has no 'value'")
        unit = entry.get("unit")
        if not isinstance(unit, str):
            raise ParameterError(
                f"{where}: field '{key}' has unit = {short(unit)}, which is not allowed; it must be "
                f"{allowed_units(spec)}"
            )
        source = entry.get("source", "")
        if not isinstance(source, str):
            raise ParameterError(
                f"{where}: field '{key}' has source = {short(source)}, which is not allowed; it must be "
                'text (source = "...")'
            )
        if not source.strip():
            raise ParameterError(f"{where}: field '{key}' has no 'source'; every value needs one")
        if not isinstance(entry.get("note", ""), str):
            raise ParameterError(f"{where}: field '{key}' has note = {short(entry['note'])}; it must be text")
        opt_out = entry.get(PLAUSIBILITY_OPT_OUT, False)
        if not isinstance(opt_out, bool):
            raise ParameterError(
                f"{where}: field '{key}' has {PLAUSIBILITY_OPT_OUT} = {short(opt_out)}, which is not "
                "allowed; it must be true or false"
            )
        raw = entry["value"]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise ParameterError(
                f"{where}: field '{key}' = {short(raw)} is not allowed; it must be a number (in {unit})"
            )
        try:
            number = float(raw)
        except OverflowError:
            raise ParameterError(
                f"{where}: field '{key}' = {short(raw)} is not allowed; it must be "
                f"{RULE_TEXT.get(spec.rule, 'a finite number')} (this integer is too large for a "
                "floating-point number)"
            ) from None
        si = to_si(number, unit, spec, where, key)
        if spec.plausible and not opt_out and rule_ok(si, spec.rule):
            check_plausible(number, unit, si, spec, where, key)
        values[key] = si
        sources[key] = source
    return values, sources


def _table(raw: dict, key: str, where: str, what: str):
    value = raw.pop(key, None)
    if value is not None and not isinstance(value, dict):
        raise ParameterError(f"{where}: field '{key}' = {short(value)} is not allowed; it must be {what}")
    return value


def _missing(where: str, values: dict, required) -> None:
    missing = [k for k in required if k not in values]
    if missing:
        raise ParameterError(f"{where}: required fields missing: {', '.join(missing)}")


def _build(cls, where, **kwargs):
    try:
        return cls(**kwargs)
    except (ParameterError, TypeError) as exc:
        raise ParameterError(f"{where}: {exc}") from None


def _looks_like_path(text: str) -> bool:
    return "/" in text or "\\" in text or text.lower().endswith(".toml")


_NAME_RULE = (
    "a string with '/' or '\\' or ending in '.toml' is a path, any other string the name of a bundled set"
)


def _resolve(spec, folder: Path, kind: str, cls: type) -> Path:
    """The file of a bundled name or a path (rule: module docstring)."""
    names = _list(folder)
    known = ", ".join(names)
    if isinstance(spec, os.PathLike):
        path, rule = Path(spec), "a Path is always read as a path"
    elif isinstance(spec, str):
        if not _looks_like_path(spec):
            if spec in names:
                return folder / f"{spec}.toml"
            hint = ""
            if spec.strip() and (Path(spec).exists() or Path(f"{spec}.toml").exists()):
                local = spec if Path(spec).exists() else f"{spec}.toml"
                hint = f"; to read the file '{local}' in the current folder, write './{local}'"
            raise ParameterError(
                f"{kind} = {spec!r} is neither a bundled {kind} ({known}) nor a path to a TOML "
                f"file ({_NAME_RULE}){hint}"
            )
        path, rule = Path(spec).expanduser(), _NAME_RULE
    else:
        raise ParameterError(
            f"{kind} = {short(spec)} is not allowed; it must be the name of a bundled {kind} "
            f"({known}), a path to a TOML file, or a {cls.__name__}"
        )
    if not path.is_file():
        state = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise ParameterError(f"{kind} file {path} {state} ({rule}; the bundled {kind}s are {known})")
    return path


def _list(folder: Path) -> list[str]:
    """The stems of the folder's TOML files (listed again only when the folder changes: a
    sweep of 10^5 cases resolves its track and vehicle names 10^5 times)."""
    try:
        stamp = folder.stat().st_mtime_ns
    except OSError:
        stamp = None
    return list(_listed(folder, stamp))


@functools.lru_cache(maxsize=16)
def _listed(folder: Path, stamp) -> tuple:
    return tuple(sorted(p.stem for p in folder.glob("*.toml")))


def list_tracks() -> list[str]:
    """Names of the bundled track parameter sets."""
    return _list(TRACK_DIR)


def list_vehicles() -> list[str]:
    """Names of the bundled vehicle parameter sets."""
    return _list(VEHICLE_DIR)


def _load_joints(items, where: str) -> tuple[tuple, dict]:
    if items is None:
        return (), {}
    if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise ParameterError(
            f"{where}: field 'joints' = {short(items)} is not allowed; it must be an array of "
            "tables, one [[joints]] table per joint (position, rotational_stiffness, optional name)"
        )
    joints, sources = [], {}
    for i, item in enumerate(items):
        at = f"{where} [[joints]] #{i + 1}"
        vals, src = _take_values(item, quantities(RailJoint), at, ("name",))
        _missing(at, vals, quantities(RailJoint))
        joints.append(_build(RailJoint, at, **vals))
        sources.update({f"joints.{i}.{k}": v for k, v in src.items()})
    return tuple(joints), sources


def load_track(track: str | Path | Track | Line = "ballast") -> Track | Line:
    """Load a track parameter set, or a line of segments.

    Parameters
    ----------
    track : str, Path, Track or Line
        A bundled name (see :func:`list_tracks`), a path to a TOML file (a ``Path``, or a
        string with ``/`` or ``\\`` or ending in ``.toml``), or a Track or Line (returned
        as it is). A file with ``[[segments]]`` tables is a line (module docstring of :mod:`railbook.line`).

    Returns
    -------
    Track or Line
        Values in SI units (see the module docstring for the file format).

    Examples
    --------
    >>> import railbook as rb
    >>> trk = rb.load_track("ballast")
    >>> trk.topology, trk.pad_stiffness, trk.sleeper_spacing  # [N/m], [m]: SI, one rail
    ('sleeper_on_ballast', 100000000.0, 0.6)
    >>> rb.load_track("my_track")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    railbook.base.fields.ParameterError: track = 'my_track' is neither a bundled track (aftrav, ...
    """
    if isinstance(track, (Track, Line)):
        return track
    path = _resolve(track, TRACK_DIR, "track", Track)
    return _track_file(path.resolve(), *_stamp(path))


def _stamp(path: Path) -> tuple:
    """(modification time, size) of a file: the key of the parsed-file caches."""
    try:
        st = path.stat()
    except OSError as exc:
        raise ParameterError(f"{path}: cannot be read ({exc.strerror or type(exc).__name__})") from None
    return st.st_mtime_ns, st.st_size


@functools.lru_cache(maxsize=64)
def _track_file(path: Path, mtime_ns: int, size: int) -> Track:
    """A track file, parsed and checked (cached until the file changes)."""
    where = str(path)
    raw = dict(_read_toml(path))
    if "segments" in raw:
        return _line(path, raw)
    rail_tab = _table(raw, "rail", where, "a [rail] table")
    slab_tab = _table(raw, "slab", where, "a [slab] table")
    joints, jsrc = _load_joints(raw.pop("joints", None), where)
    if rail_tab is None:
        raise ParameterError(f"{where}: the [rail] table is missing")
    rvals, rsrc = _take_values(rail_tab, quantities(Rail), f"{where} [rail]", ("name", "theory"))
    _missing(f"{where} [rail]", rvals, quantities(Rail))
    rail = _build(Rail, f"{where} [rail]", **{"name": "rail", **rvals})
    slab, ssrc = None, {}
    if slab_tab is not None:
        svals, ssrc = _take_values(slab_tab, quantities(Slab), f"{where} [slab]", ("name",))
        _missing(f"{where} [slab]", svals, quantities(Slab))
        slab = _build(Slab, f"{where} [slab]", **{"name": "slab", **svals})
    vals, src = _take_values(raw, quantities(Track), where, ("name", "description", "topology"))
    _missing(
        where,
        vals,
        ("name", "topology", "length", "sleeper_spacing", "pad_stiffness", "pad_damping", "sleeper_mass"),
    )
    src.update({f"rail.{k}": v for k, v in rsrc.items()})
    src.update({f"slab.{k}": v for k, v in ssrc.items()})
    src.update(jsrc)
    return _build(Track, where, rail=rail, slab=slab, joints=joints, sources=src, **vals)


#: the declarations of a line file's numbers (``[[segments]]``, ``[transition]``, ``[[voids]]``)
_SEGMENT = {"length": Quantity("m", "pos", (1.0, 1e5), "segment length")}
_ZONE = {
    "length": Quantity("m", "pos", (0.5, 1e3), "length of a graded transition zone"),
    "factor": Quantity("1", "pos", (0.01, 100.0), "factor of the graded field next to the junction"),
}
_VOID = {
    "x": Quantity("m", "finite", None, "position of a hanging sleeper along the line"),
    "gap": Quantity("m", "nonneg", (1e-6, 0.05), "void between the sleeper and what it rests on"),
}


def _line(path: Path, raw: dict) -> Line:
    """A line file (module docstring of railbook.line): ``name``, optional ``description``,
    ``[[segments]]`` (``track`` = a bundled name or a path relative to the file, ``length``),
    an optional ``[transition]`` (length, field, factor, steps, side: railbook.lines.graded_zone)
    and optional ``[[voids]]`` (x, gap: railbook.lines.hanging_sleepers)."""
    where = str(path)
    items = raw.pop("segments")
    transition = raw.pop("transition", None)
    voids = raw.pop("voids", None)
    extra = set(raw) - {"name", "description"}
    if extra:
        raise ParameterError(
            f"{where}: unknown field(s) {sorted(extra)} in a line file; allowed: name, description, "
            "segments, transition, voids"
        )
    for key in ("name", "description"):
        if key in raw and not isinstance(raw[key], str):
            raise ParameterError(
                f"{where}: field '{key}' = {short(raw[key])} is not allowed; it must be text"
            )
    if not isinstance(items, list) or not items or not all(isinstance(t, dict) for t in items):
        raise ParameterError(f"{where}: 'segments' must be one or more [[segments]] tables (track, length)")
    segs = []
    for i, item in enumerate(items):
        at = f"{where} [[segments]] #{i + 1}"
        item = dict(item)
        name = item.pop("track", None)
        if not isinstance(name, str) or not name.strip():
            raise ParameterError(
                f"{at}: field 'track' = {short(name)} is not allowed; it must be a track name or path"
            )
        vals, _ = _take_values(item, _SEGMENT, at, ())
        _missing(at, vals, _SEGMENT)
        ref = name if not _looks_like_path(name) else str((path.parent / name).expanduser())
        trk = load_track(ref)
        if isinstance(trk, Line):
            raise ParameterError(f"{at}: track = {name!r} is a line; a segment must be a track")
        if trk.joints:
            raise ParameterError(
                f"{at}: track = {name!r} has rail joints; a segment of a line cannot carry them"
            )
        if vals["length"] < trk.sleeper_spacing:
            raise ParameterError(
                f"{at}: length = {vals['length']:g} m is shorter than the sleeper spacing of {name!r}"
            )
        segs.append(Segment(trk, vals["length"]))
    label = raw.get("name") or "->".join(s.track.name for s in segs)
    try:
        line = Line(label, tuple(segs), description=raw.get("description", ""))
    except ValueError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if transition is not None:
        if not isinstance(transition, dict):
            raise ParameterError(f"{where}: 'transition' must be a [transition] table")
        t = dict(transition)
        plain = {k: t.pop(k) for k in ("field", "steps", "side") if k in t}
        vals, _ = _take_values(t, _ZONE, f"{where} [transition]", ())
        _missing(f"{where} [transition]", vals, _ZONE)
        try:
            zone = GradedZone(
                vals["length"],
                plain.get("field", "ballast_stiffness"),
                vals["factor"],
                int(plain.get("steps", 4)),
                plain.get("side", "before"),
            )
            if (
                zone.field not in SUPPORT_FIELDS
                or zone.side not in ("before", "after", "both")
                or not 1 <= zone.steps <= 100
            ):
                raise ValueError(
                    f"field, steps or side: field must be one of {', '.join(SUPPORT_FIELDS)}, steps 1 to "
                    "100, side before, after or both"
                )
            line = line.with_zone(zone)
        except (ValueError, TypeError) as exc:
            raise ParameterError(f"{where} [transition]: {exc}") from None
    if voids is not None:
        if not isinstance(voids, list) or not all(isinstance(v, dict) for v in voids):
            raise ParameterError(f"{where}: 'voids' must be [[voids]] tables (x, gap)")
        gaps = line.gap().copy()
        xs = line.x_sleepers
        for i, v in enumerate(voids):
            at = f"{where} [[voids]] #{i + 1}"
            vals, _ = _take_values(dict(v), _VOID, at, ())
            _missing(at, vals, _VOID)
            k = int(np.argmin(np.abs(xs - vals["x"])))
            if (
                abs(xs[k] - vals["x"])
                > 0.5 * line.segments[line.segment_of_support[k]].track.sleeper_spacing + 1e-9
            ):
                raise ParameterError(
                    f"{at}: x = {vals['x']:g} m lies outside the line's supports ({xs[0]:g} to {xs[-1]:g} m)"
                )
            gaps[k] = vals["gap"]
        line = line.with_gaps(gaps)
    return line


def load_vehicle(vehicle: str | Path | Vehicle = "hs17t") -> Vehicle:
    """Load a vehicle parameter set.

    Parameters
    ----------
    vehicle : str, Path or Vehicle
        A bundled name (see :func:`list_vehicles`), a path to a TOML file (a ``Path``, or a
        string with ``/`` or ``\\`` or ending in ``.toml``), or a Vehicle (returned as it is).

    Returns
    -------
    Vehicle
        Values in SI units, per wheel (see the module docstring for the file format).
    """
    if isinstance(vehicle, Vehicle):
        return vehicle
    path = _resolve(vehicle, VEHICLE_DIR, "vehicle", Vehicle)
    return _vehicle_file(path.resolve(), *_stamp(path))


@functools.lru_cache(maxsize=64)
def _vehicle_file(path: Path, mtime_ns: int, size: int) -> Vehicle:
    """A vehicle file, parsed and checked (cached until the file changes)."""
    where = str(path)
    specs = quantities(Vehicle)
    vals, src = _take_values(_read_toml(path), specs, where, ("name", "description"))
    _missing(where, vals, ["name"] + [k for k in specs if k not in VEHICLE_OPTIONAL])
    vals.setdefault("hertz_stiffness", None)  # derived from C_H (railbook.parameters.Vehicle)
    return _build(Vehicle, where, sources=src, **vals)
