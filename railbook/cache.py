"""Where the results of finished cases are kept: a cache folder of one JSON file per case.

A case's record (railbook.engine.summarise) holds its amplification factors and extremes,
its per-wheel DAFs and its envelopes along the track. In a :class:`CacheFolder` it is the
file ``<key>.json``, keyed by :meth:`railbook.case.Case.key` (a hash of everything that
determines the result), written atomically and carrying a checksum: a killed sweep restarted
computes only what is missing, a changed parameter recomputes exactly the cases it affects,
and a corrupted or unreadable file is detected and recomputed. The same folder serves every
sweep, the explorer and the notebooks.

A folder in which nothing can be written (a colleague's published results) is read, and
written nowhere; if it lacks cases that a sweep needs, the sweep is refused before anything is
computed (railbook.engine.run), since they could be kept nowhere.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import warnings
from pathlib import Path

from .base import files

#: the record's scalar values (railbook.engine.SUMMARY) and arrays are lists of floats;
#: NaN (a shorter array padded) is written as null
_RECORD_KEYS = ("values", "arrays")


def _checksum(key: str, record: dict) -> str:
    payload = {"key": key, **{k: v for k, v in record.items() if k not in ("key", "checksum", "labels")}}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _plain(record: dict) -> dict:
    """The record with NaN as None (JSON has no NaN)."""
    arrays = {
        k: [None if not math.isfinite(x) else float(x) for x in v]
        for k, v in record.get("arrays", {}).items()
    }
    return {"values": {k: float(v) for k, v in record["values"].items()}, "arrays": arrays, **_extra(record)}


def _extra(record: dict) -> dict:
    return {k: v for k, v in record.items() if k not in _RECORD_KEYS}


def _valid(rec: dict, key: str, scalars) -> bool:
    values, arrays = rec.get("values"), rec.get("arrays", {})
    return (
        rec.get("key") == key
        and isinstance(values, dict)
        and set(values) == set(scalars)
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values.values())
        and isinstance(arrays, dict)
        and all(
            isinstance(a, list) and all(x is None or isinstance(x, (int, float)) for x in a)
            for a in arrays.values()
        )
        and rec.get("checksum") == _checksum(key, rec)
    )


def read_cached(folder: Path, key: str, scalars=None):
    """The record of case ``key`` cached in ``folder``, or None (missing; corrupted or
    unreadable: warned, to be recomputed).

    Parameters
    ----------
    folder : Path
    key : str  railbook.case.Case.key()
    scalars : iterable of str, optional  the scalar names a record must hold (default
        railbook.engine.SUMMARY)
    """
    if scalars is None:
        from .engine import SUMMARY as scalars
    path = Path(folder) / f"{key}.json"
    why = "is corrupted"
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise IsADirectoryError(0, "not a regular file")
        rec = json.loads(path.read_bytes().decode("utf-8"))
        ok = isinstance(rec, dict) and _valid(rec, key, scalars)
    except FileNotFoundError:
        return None
    except OSError as exc:
        ok, why = False, f"cannot be read ({exc.strerror or type(exc).__name__})"
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError):
        ok = False
    if not ok:
        warnings.warn(f"cache file {path} {why}; the case is recomputed", RuntimeWarning, stacklevel=3)
        return None
    arrays = {k: [math.nan if x is None else float(x) for x in v] for k, v in rec.get("arrays", {}).items()}
    extra = {k: v for k, v in rec.items() if k not in ("key", "checksum", *_RECORD_KEYS)}
    return {"values": rec["values"], "arrays": arrays, **extra}


def write_cached(folder: Path, key: str, case, record: dict) -> bool:
    """Keep the record of a finished case in the cache folder (atomically).

    Returns False, with a warning, if the file cannot be written (the result is kept in
    memory; only resuming it is lost).
    """
    rec = {"key": key, "labels": {**case.labels(), "dt": case.dt}, **_plain(record)}
    rec["checksum"] = _checksum(key, rec)
    path = Path(folder) / f"{key}.json"
    try:
        files.write_atomic(path, json.dumps(rec, indent=1, sort_keys=True).encode())
    except OSError as exc:
        warnings.warn(
            f"cache file {path} cannot be written ({exc.strerror or type(exc).__name__}); the "
            "work goes on, but this case will be computed again on a rerun",
            RuntimeWarning,
            stacklevel=3,
        )
        return False
    return True


class CacheFolder:
    """A cache folder of finished cases (module docstring): ``get``, ``put``.

    Parameters
    ----------
    path : str or os.PathLike  the folder (created if missing, unless it cannot be: then a
        ValueError before any computation)
    what : str  the argument's name in messages
    """

    def __init__(self, path, what: str = "cache"):
        p = files.as_path(path, what)
        self.shown, self.what = os.fspath(path), what
        self.read_only = ""  # why nothing can be written here ("" : it can)
        self._written = set()  # the keys put by this object
        if p.is_dir() and (p / "zarr.json").exists():  # its case files would land in the store
            raise ValueError(
                f"{what} = {self.shown!r} is not allowed; it is a Zarr store (a sweep's store= ), not a "
                "cache folder"
            )
        if p.is_dir():
            try:
                files.check_folder(p, what)
            except ValueError as exc:
                if not os.access(p, os.R_OK | os.X_OK):
                    raise ValueError(
                        f"{what} = {self.shown!r} is not allowed; the folder cannot be read"
                    ) from None
                self.read_only = str(exc).split("; ", 1)[-1]
            self.path = p
        else:
            self.path = files.check_folder(path, what, create=True)

    @property
    def writable(self) -> bool:
        return not self.read_only

    def refuse_missing(self, missing: int, total: int) -> None:
        """ValueError (before computing) if the folder is read-only and lacks cases."""
        if missing and self.read_only:
            raise ValueError(
                f"{self.what} = {self.shown!r} is not allowed: it is read-only ({self.read_only}) and lacks "
                f"{missing} of the {total} cases asked for, which could be kept nowhere; give a writable "
                "folder (a read-only one is read when it holds every case)"
            )

    def get(self, key: str, index=None):
        """The record of case ``key``, or None (``index``, its place in a grid, is not needed:
        a cache folder is addressed by key)."""
        return read_cached(self.path, key)

    def put(self, key: str, case, record: dict, index=None) -> None:
        """Keep a finished case (atomically; warns if it cannot be written). A case at several
        places of a grid is written once; a file found unreadable is written again."""
        if key not in self._written:
            self._written.add(key)
            write_cached(self.path, key, case, record)
