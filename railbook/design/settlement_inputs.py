"""The inputs of the settlement laws (railbook.design.settlement): their checks, with the one
message form ("name = value is not allowed; it must be ..."), and their defaults, each with
unit and source, read from ``data/settlement/laws.toml``."""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path

import numpy as np

from ..base.resources import data_dir

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: the SI unit each default in laws.toml must be written in: {table: {name: unit}}
UNITS = {
    "varandas": {
        "alpha": "1",
        "beta": "1",
        "gamma": "m",
        "N0": "1",
        "F0": "N",
        "levels": "1",
        "max_force": "N",
    },
    "li_selig": {
        "soil": "1",
        "compressive_strength": "Pa",
        "depth": "m",
        "thickness": "m",
        "sublayers": "1",
        "support_width": "m",
        "support_length": "m",
    },
    "li_selig.classes": {"a": "1", "b": "1", "m": "1"},
    "sato": {"gamma": "m", "alpha": "1", "beta": "m", "reference_force": "N", "load_exponent": "1"},
    "shenton": {"K1": "m", "K2": "m", "power": "1", "reference_force": "N", "load_exponent": "1"},
}


# ---------------------------------------------------------------------------------------------
# argument checks: one message form, "name = value is not allowed; it must be ..."


def _shown(value) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, str) and value.startswith("<"):  # a description such as <array of shape (3,)>
        return value
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({len(text)} characters)"


def _refuse(name, value, allowed, unit=""):
    raise ValueError(
        f"{name} = {_shown(value)} is not allowed; it must be {allowed}" + (f" [{unit}]" if unit else "")
    )


def _is_real(value) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, (bool, np.bool_))
        and math.isfinite(value)
    )


def _number(name, value, unit="", *, lo=0.0, lo_open=True, hi=None):
    """A finite float > lo (>= lo when not lo_open, <= hi when hi is given), else ValueError."""
    allowed = f"a finite number {'>' if lo_open else '>='} {lo:g}" + (
        f" and <= {hi:g}" if hi is not None else ""
    )
    ok = _is_real(value) and (value > lo if lo_open else value >= lo) and (hi is None or value <= hi)
    if not ok:
        _refuse(name, value, allowed, unit)
    return float(value)


def _whole(name, value, lo=1, hi=None):
    """A whole number >= lo (and <= hi; an int, or a float such as 1e6 with no fraction), else
    ValueError."""
    if not (_is_real(value) and float(value).is_integer() and value >= lo and (hi is None or value <= hi)):
        _refuse(name, value, f"a whole number >= {lo}" + (f" and <= {hi:g}" if hi is not None else ""))
    return int(value)


def _where(index, labels) -> str:
    """'(traffic='freight', sleeper=3)' for an index tuple and the labels of each axis."""
    parts = [
        f"{dim}={_shown(lab[i]) if lab is not None else i}" for i, (dim, lab) in zip(index, labels.items())
    ]
    return "(" + ", ".join(parts) + ")"


def _refuse_at(name, values, bad, labels, allowed, unit=""):
    """ValueError naming the first bad entry of ``values`` and where it is, if ``bad`` has any."""
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        more = int(bad.sum()) - 1
        raise ValueError(
            f"{name} = {_shown(values[index])} at {_where(index, labels)} is not allowed; "
            f"it must be {allowed}"
            + (f" [{unit}]" if unit else "")
            + (f" ({more} more such values)" if more else "")
        )


def _float_array(name, value):
    """``value`` as a float array, refused unless it holds real numbers (not booleans, text,
    complex numbers or None, which numpy would turn into numbers or NaN)."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        a = None
    if a is None or a.dtype.kind not in "iuf":
        shown = (
            value
            if a is not None and a.ndim == 0
            else f"<{type(value).__name__} of {getattr(a, 'dtype', '?')}>"
        )
        _refuse(name, shown, "a real number or an array of them (not booleans, text, complex or None)")
    return np.array(a, dtype=float)


def _step_inputs(forces, cycles, n_sleepers, names=("forces", "cycles"), labels=None):
    """forces (n_traffic, n_sleepers) and cycles (n_traffic,) as checked float arrays."""
    fname, cname = names
    f = _float_array(fname, forces)
    if f.ndim != 2 or f.shape[1] != n_sleepers:
        _refuse(fname, f"<array of shape {f.shape}>", f"a 2-D array of shape (n_traffic, {n_sleepers})")
    c = _float_array(cname, cycles)
    if c.shape != (f.shape[0],):
        _refuse(
            cname, f"<array of shape {c.shape}>", f"a 1-D array of {f.shape[0]} counts, one per traffic type"
        )
    labels = labels or {"traffic": None, "sleeper": None}
    _refuse_at(fname, f, ~np.isfinite(f) | (f < 0), labels, "a finite number >= 0", "N")
    _refuse_at(cname, c, ~np.isfinite(c) | (c < 0), {"traffic": labels["traffic"]}, "a finite number >= 0")
    return f, c


# ---------------------------------------------------------------------------------------------
# the defaults in data/settlement/laws.toml


def _laws_file() -> Path:
    return data_dir() / "settlement" / "laws.toml"


def _read_table(path, name, table, units) -> dict:
    out = {}
    for key, unit in units.items():
        entry = table.get(key)
        if not isinstance(entry, dict) or "value" not in entry or not str(entry.get("source", "")).strip():
            raise ValueError(
                f"{path}: [{name}] {key} must be written as {{ value = ..., unit = ..., source = ... }}"
            )
        if entry.get("unit") != unit:
            raise ValueError(
                f"{path}: [{name}] {key} has unit {entry.get('unit')!r}; railbook reads it in {unit!r} (SI): "
                f"write the value in {unit!r}"
            )
        out[key] = entry["value"]
    return out


@functools.lru_cache(maxsize=4)
def _defaults(path: str | None = None) -> dict:
    """{law: {name: value}} from laws.toml, every unit checked against :data:`UNITS`."""
    path = str(path or _laws_file())
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    out = {}
    for name in ("varandas", "li_selig", "sato", "shenton"):
        if not isinstance(raw.get(name), dict):
            raise ValueError(f"{path}: the table [{name}] is missing")
        out[name] = _read_table(path, name, raw[name], UNITS[name])
    classes = raw["li_selig"].get("classes", {})
    if not classes:
        raise ValueError(f"{path}: the soil classes [li_selig.classes.*] are missing")
    out["li_selig"]["classes"] = {
        soil: _read_table(path, f"li_selig.classes.{soil}", tab, UNITS["li_selig.classes"])
        for soil, tab in classes.items()
    }
    return out


def _filled(law: str, given: dict) -> dict:
    """The arguments given, the missing (None) ones from laws.toml."""
    defaults = _defaults()[law]
    return {k: (defaults[k] if v is None else v) for k, v in given.items()}
