"""Where a large sweep's results are kept: one chunked Zarr store, written by regions as the
cases finish (``railbook.sweep(..., store="sweep.zarr")``).

A :class:`ZarrStore` is the grid's Dataset on disk (railbook.engine.to_dataset: the same
variables, coordinates and attributes), each case at its place in the grid. The engine
(railbook.engine.run) calls :meth:`ZarrStore.begin` first, which creates the arrays with the
grid's shape, coordinates and attrs (or opens those of an earlier run of the same grid);
finished cases are :meth:`~ZarrStore.put` into in-memory blocks of whole chunks, and a block
is written when every case of its chunk is done, every ``flush_seconds`` and at the end
(:meth:`~ZarrStore.end`, whatever happened), so nothing is rewritten piecewise and the
workers (any executor, dask.distributed included) only compute: the process that runs the
sweep is the only writer. No record is held in memory beyond the blocks being filled; the
sweep returns the Dataset opened from the store (:meth:`~ZarrStore.dataset`: loaded when it
is small, lazily when it is large).

**Resume.** Beside the results the store keeps, in its group ``progress``, a boolean
``done`` over the grid and the key of each finished case (railbook.case.Case.key, 32
bytes). A killed sweep restarted on the same store computes only what is missing, and a
changed parameter recomputes exactly the cases it changes; the data of a block are written
before its ``done``, so a case marked done is on disk. Every chunk carries a CRC-32C: a
chunk that cannot be read is warned about and its cases are computed again. A store of
another grid (other dimensions, labels or sleepers) is refused, not overwritten; a store in
a folder that cannot be written is read, and refused if it lacks cases.

Zarr (``pip install railbook[zarr]``, Python >= 3.11) is imported when a store is used, not
by ``import railbook``.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import time
import warnings

import numpy as np

from .base import files

#: the group of the bookkeeping arrays (done, keys) and the store's identity attrs
PROGRESS = "progress"
#: bytes of one chunk of the largest variable (an envelope along the track), about
CHUNK_BYTES = 2 * 1024 * 1024
#: a store's Dataset larger than this is returned lazily (loaded on access) [bytes]
LAZY_BYTES = 512 * 1024 * 1024
#: most bytes of blocks held in memory before the oldest are written out
MAX_BUFFER_BYTES = 256 * 1024 * 1024
#: the key of a case (a SHA-256) as bytes
_KEY_BYTES = 32


def _zarr():
    try:
        import zarr
    except ImportError:
        raise ImportError(
            "store = '....zarr' needs the zarr package (Python >= 3.11): pip install 'railbook[zarr]'"
        ) from None
    return zarr


def _codecs():
    from zarr.codecs import Crc32cCodec, ZstdCodec

    return [ZstdCodec(level=1), Crc32cCodec()]


def case_chunks(shape: tuple, row_bytes: int, chunk_bytes: int | None = None) -> tuple:
    """The chunks over a grid's dims: whole trailing dims (the realisations first), as many
    cases as fit ``chunk_bytes`` (default CHUNK_BYTES) at ``row_bytes`` per case."""
    room = max(1, (CHUNK_BYTES if chunk_bytes is None else chunk_bytes) // max(row_bytes, 1))
    chunks = []
    for n in reversed(shape):
        c = max(1, min(n, room))
        chunks.append(c)
        room = room // n if c == n else 1
    return tuple(reversed(chunks))


class _Block:
    """The in-memory copy of one chunk of every variable, being filled."""

    def __init__(self, data: dict, done: np.ndarray, keys: np.ndarray):
        self.data, self.done, self.keys = data, done, keys
        self.dirty = False
        self.nbytes = sum(a.nbytes for a in data.values()) + done.nbytes + keys.nbytes


class ZarrStore:
    """A sweep's results in one chunked Zarr store (module docstring): ``begin``, ``has``,
    ``get``, ``put``, ``end``, ``dataset``.

    Parameters
    ----------
    path : str or os.PathLike  the store (a folder, conventionally ``*.zarr``; created if
        missing, unless it cannot be: then a ValueError before any computation)
    what : str  the argument's name in messages
    flush_seconds : float  [s] most time a finished case waits in memory before it is
        written (a killed sweep loses at most that much work)
    """

    def __init__(self, path, what: str = "store", flush_seconds: float = 10.0):
        p = files.as_path(path, what)
        self.shown, self.what = os.fspath(path), what
        if (
            not isinstance(flush_seconds, (int, float))
            or isinstance(flush_seconds, bool)
            or flush_seconds < 0
        ):
            raise ValueError(f"flush_seconds = {flush_seconds!r} is not allowed; it must be a number >= 0")
        self.flush_seconds = float(flush_seconds)
        self.read_only = ""
        try:
            st = p.stat()
        except FileNotFoundError:
            st = None
        except OSError as exc:
            raise ValueError(f"{what} = {self.shown!r} is not allowed; {exc.strerror or exc}") from None
        if st is not None:
            if not stat.S_ISDIR(st.st_mode):
                raise ValueError(f"{what} = {self.shown!r} is not allowed; it is a file, not a Zarr store")
            if not (p / "zarr.json").exists() and any(p.iterdir()):
                raise ValueError(
                    f"{what} = {self.shown!r} is not allowed; the folder is not empty and is not a Zarr "
                    "store: give a new path (e.g. sweep.zarr)"
                )
            try:
                files.check_folder(p, what)
            except ValueError as exc:
                if not os.access(p, os.R_OK | os.X_OK):
                    raise ValueError(
                        f"{what} = {self.shown!r} is not allowed; the store cannot be read"
                    ) from None
                self.read_only = str(exc).split("; ", 1)[-1]
        else:
            files.check_folder(p, what)  # could it be created? (nothing is created here)
        self.path = p
        self.grid = None

    # --- the engine's interface ----------------------------------------------------------
    @property
    def writable(self) -> bool:
        return not self.read_only

    def begin(self, grid) -> None:
        """Create the arrays of ``grid`` (or open those of an earlier run of the same grid)."""
        from . import engine

        zarr = _zarr()
        self.grid = grid
        self.dims = tuple(d.name for d in grid.dims)
        self.shape = grid.shape
        self.n_wheel, self.lo, self.hi = engine.extent(grid)
        coords = engine.coordinates(grid, self.n_wheel, self.lo, self.hi)
        self.layout = _layout_digest(self.dims, self.shape, coords)
        self.variables = {k: (self.dims, engine.meta(k)) for k in engine.SUMMARY}
        for k, along in engine.ARRAYS.items():
            self.variables[k] = (self.dims + (along,), engine.meta(k))
        self.trailing = {
            k: (self.n_wheel if along == "wheel" else self.hi - self.lo) for k, along in engine.ARRAYS.items()
        }
        row = 8 * max([1, *self.trailing.values()])
        self.chunks = case_chunks(self.shape, row)
        self.blocks = {}
        self.last_flush = time.monotonic()
        if (self.path / "zarr.json").exists():
            self._open(zarr, coords)
        elif self.read_only:
            raise ValueError(
                f"{self.what} = {self.shown!r} is not allowed; it is read-only ({self.read_only})"
            )
        else:
            self._create(zarr, coords)
        if not self.read_only:  # this run's options from the start (the rest when it ends: annotate)
            self._put_attrs(zarr, engine.option_attrs(grid.options))

    def refuse_missing(self, missing: int, total: int) -> None:
        """ValueError (before computing) if the store is read-only and lacks cases."""
        if missing and self.read_only:
            raise ValueError(
                f"{self.what} = {self.shown!r} is not allowed: it is read-only ({self.read_only}) and lacks "
                f"{missing} of the {total} cases asked for, which could be kept nowhere; give a writable "
                "store (a read-only one is read when it holds every case)"
            )

    def has(self, key: str, index) -> bool:
        """Whether the case ``key`` at ``index`` is done (with this key)."""
        return bool(self.done[index]) and self.keys[index].tobytes() == bytes.fromhex(key)

    def get(self, key: str, index):
        """The record of the case at ``index`` (railbook.engine.summarise's, padded to the
        store's wheels and sleepers), or None if it is not done with this key."""
        from .engine import ARRAYS, SUMMARY

        if not self.has(key, index):
            return None
        block, local = self._block(index)
        return {
            "values": {k: float(block.data[k][local]) for k in SUMMARY},
            "arrays": {k: block.data[k][local].tolist() for k in ARRAYS},
            "sleeper0": self.lo,
        }

    def forget(self, indices) -> None:
        """Clear the cases at ``indices`` that are done with another key (a changed option, such
        as the window or a track's parameter under its old name): their results NaN and not
        done, written before anything is computed, so that a sweep interrupted before it
        recomputes them leaves no stale result marked done among the new ones."""
        if self.read_only:
            return
        stale = [index for index in indices if self.done[index]]
        for index in stale:
            block, local = self._block(index)
            for a in block.data.values():
                a[local] = np.nan
            block.done[local] = False
            block.keys[local] = 0
            block.dirty = True
            self.done[index] = False
            self.keys[index] = 0
            self._bound_memory()
        if stale:
            self.flush()

    def put(self, key: str, case, record: dict, index) -> None:
        """Keep a finished case at ``index`` (in its block; written as module docstring says)."""
        from .engine import ARRAYS, SUMMARY

        if self.read_only:
            return
        block, local = self._block(index)
        for k in SUMMARY:
            block.data[k][local] = record["values"][k]
        for k, along in ARRAYS.items():
            a = np.asarray(record["arrays"][k], float)
            start = 0 if along == "wheel" else record.get("sleeper0", self.lo) - self.lo
            row = block.data[k][local]
            if start < 0 or start + len(a) > len(row):
                raise ValueError(
                    f"{self.what} = {self.shown!r}: the case at {index} has {k} of {len(a)} values from "
                    f"{start}, outside the store's {len(row)}"
                )
            row[:] = np.nan
            row[start : start + len(a)] = a
        block.done[local] = True
        block.keys[local] = np.frombuffer(bytes.fromhex(key), np.uint8)
        block.dirty = True
        self.done[index] = True
        self.keys[index] = block.keys[local]
        c = self._chunk_of(index)
        if self.done[self._slices(c)].all():
            self._write(c, drop=True)
        elif time.monotonic() - self.last_flush >= self.flush_seconds:
            self.flush()
        self._bound_memory()

    def end(self) -> None:
        """Write every block still in memory (called by the engine last, whatever happened)."""
        if self.grid is not None and not self.read_only:
            self.flush()
        self.blocks = {}

    def flush(self) -> None:
        """Write the blocks that hold cases not written yet."""
        for c in [c for c, b in self.blocks.items() if b.dirty]:
            self._write(c, drop=False)
        self.last_flush = time.monotonic()

    def dataset(self, lazy: bool | None = None):
        """The store's Dataset (railbook.engine.to_dataset's variables, coordinates and attrs).

        Parameters
        ----------
        lazy : bool, optional  open it lazily (arrays read when used); default: when it is
            larger than LAZY_BYTES
        """
        import xarray as xr

        _zarr()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # zarr format 3's extensions
            ds = xr.open_zarr(self.path, consolidated=False, chunks=None)
        order = [k for k in (self.variables if self.grid is not None else ()) if k in ds.data_vars]
        ds = ds[order + [k for k in ds.data_vars if k not in order]]
        if lazy is None:
            lazy = ds.nbytes > LAZY_BYTES
        return ds if lazy else ds.load()

    def annotate(self, ds) -> None:
        """Write the variables of ``ds`` over (some of) the grid's dims that are not the
        engine's, and its attrs (railbook.sweep: the speed of the largest DAF, the
        parameters); rewritten on every run, as they derive from all the results."""
        if self.read_only:
            return
        zarr = _zarr()
        g = zarr.open_group(self.path, mode="a")
        have = set(g.array_keys())
        for k, v in ds.data_vars.items():
            if k in self.variables or not set(v.dims) <= set(self.dims):
                continue  # the engine's variables are the store's own
            if k in have and g[k].shape == v.shape and g[k].dtype == v.dtype:
                g[k][...] = v.values  # derived from the results: rewritten with them
                continue
            chunks = tuple(self.chunks[self.dims.index(d)] for d in v.dims)
            a = g.create_array(
                k,
                shape=v.shape,
                chunks=chunks,
                dtype=v.dtype,
                fill_value=np.nan if v.dtype.kind == "f" else 0,
                dimension_names=v.dims,
                attributes=dict(v.attrs),
                compressors=_codecs(),
                overwrite=True,
            )
            a[...] = v.values
        self._put_attrs(zarr, ds.attrs)

    def _put_attrs(self, zarr, attrs) -> None:
        """The store's attrs replaced by ``attrs`` (an earlier run's go; xarray's list of the
        coordinates that are not dimensions stays)."""
        g = zarr.open_group(self.path, mode="a")
        attrs = {k: _plain(v) for k, v in attrs.items()}
        if "coordinates" in g.attrs:
            attrs["coordinates"] = g.attrs["coordinates"]
        g.attrs.put(attrs)

    # --- inside ------------------------------------------------------------------------------
    def _create(self, zarr, coords) -> None:
        import xarray as xr

        c = {}
        for k, (dims, values, attrs) in coords.items():
            values = np.asarray(values)
            if values.dtype.kind == "U":  # variable-length strings (zarr 3's fixed-length are not stable)
                values = values.astype(object)
            c[k] = (dims, values, attrs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            xr.Dataset(coords=c).to_zarr(self.path, mode="w", consolidated=False, zarr_format=3)
        g = zarr.open_group(self.path, mode="a")
        for k, (dims, attrs) in self.variables.items():
            shape = self.shape + ((self.trailing[k],) if k in self.trailing else ())
            chunks = self.chunks + ((self.trailing[k],) if k in self.trailing else ())
            g.create_array(
                k,
                shape=shape,
                chunks=chunks,
                dtype="f8",
                fill_value=np.nan,
                dimension_names=dims,
                attributes=dict(attrs),
                compressors=_codecs(),
            )
        p = g.require_group(PROGRESS)
        p.create_array(
            "done",
            shape=self.shape,
            chunks=self.chunks,
            dtype=bool,
            fill_value=False,
            dimension_names=self.dims,
            attributes={"long_name": "the case is done (its results are in the store)"},
            compressors=_codecs(),
        )
        p.create_array(
            "keys",
            shape=self.shape + (_KEY_BYTES,),
            chunks=self.chunks + (_KEY_BYTES,),
            dtype="u1",
            fill_value=0,
            dimension_names=self.dims + ("key_byte",),
            attributes={"long_name": "the key of the done case (railbook.case.Case.key, SHA-256)"},
            compressors=_codecs(),
        )
        # written last: a store without it is one whose creation was interrupted
        p.attrs.put({"layout": self.layout, "writer": "railbook"})
        self.done = np.zeros(self.shape, bool)
        self.keys = np.zeros(self.shape + (_KEY_BYTES,), np.uint8)
        self.bad = set()

    def _open(self, zarr, coords) -> None:
        try:
            g = zarr.open_group(self.path, mode="r")
            p = g[PROGRESS]
            layout = p.attrs.get("layout")
        except Exception as exc:  # noqa: BLE001 - any failure to read it: not one of ours
            raise ValueError(
                f"{self.what} = {self.shown!r} is not allowed; it cannot be read as a railbook store "
                f"({type(exc).__name__}: {exc})"
            ) from None
        if layout is None and not self.read_only:  # interrupted while being created: start over
            return self._create(zarr, coords)
        if layout != self.layout:
            raise ValueError(
                f"{self.what} = {self.shown!r} is not allowed; it holds the results of another grid (other "
                "dimensions, labels or sleepers): give a new path, or remove the store to start over"
            )
        x = np.asarray(coords["x_sleeper"][1], float)
        if not self.read_only and not np.array_equal(g["x_sleeper"][...], x, equal_nan=True):
            # a track of another length (a changed parameter): its cases have other keys, so
            # they are computed again; the positions of its sleepers are the new ones
            zarr.open_group(self.path, mode="a")["x_sleeper"][...] = x
        self.done = np.zeros(self.shape, bool)
        self.keys = np.zeros(self.shape + (_KEY_BYTES,), np.uint8)
        self.bad = set()
        for c in np.ndindex(*self._n_chunks()):
            sl = self._slices(c)
            try:
                done = p["done"][sl]
                keys = p["keys"][sl]
                if done.any():
                    for k in self.variables:  # every chunk that holds results is read once: intact?
                        g[k][sl]
            except Exception as exc:  # noqa: BLE001 - a chunk that cannot be read is recomputed
                warnings.warn(
                    f"{self.shown}: chunk {c} cannot be read ({type(exc).__name__}: {exc}); its cases are "
                    "computed again",
                    RuntimeWarning,
                    stacklevel=4,
                )
                self.bad.add(c)
                continue
            self.done[sl], self.keys[sl] = done, keys

    def _n_chunks(self) -> tuple:
        return tuple(-(-n // c) for n, c in zip(self.shape, self.chunks))

    def _chunk_of(self, index) -> tuple:
        return tuple(int(i) // c for i, c in zip(index, self.chunks))

    def _slices(self, c) -> tuple:
        return tuple(slice(i * n, min((i + 1) * n, s)) for i, n, s in zip(c, self.chunks, self.shape))

    def _block(self, index):
        """(the block of the chunk holding ``index``, the index within it)."""
        c = self._chunk_of(index)
        local = tuple(int(i) - k * n for i, k, n in zip(index, c, self.chunks))
        block = self.blocks.get(c)
        if block is None:
            sl = self._slices(c)
            shape = tuple(s.stop - s.start for s in sl)
            if self.done[sl].any() and c not in self.bad:
                g = _zarr().open_group(self.path, mode="r")
                data = {k: np.array(g[k][sl], float) for k in self.variables}
            else:
                data = {
                    k: np.full(shape + ((self.trailing[k],) if k in self.trailing else ()), np.nan)
                    for k in self.variables
                }
            block = self.blocks[c] = _Block(data, self.done[sl].copy(), self.keys[sl].copy())
        return block, local

    def _write(self, c, drop: bool) -> None:
        block = self.blocks[c]
        if block.dirty:
            g = _zarr().open_group(self.path, mode="a")
            sl = self._slices(c)
            for k, a in block.data.items():  # the results first, then which are done
                g[k][sl] = a
            g[PROGRESS]["keys"][sl] = block.keys
            g[PROGRESS]["done"][sl] = block.done
            self.bad.discard(c)
            block.dirty = False
        if drop:
            del self.blocks[c]

    def _bound_memory(self) -> None:
        while len(self.blocks) > 1 and sum(b.nbytes for b in self.blocks.values()) > MAX_BUFFER_BYTES:
            self._write(next(iter(self.blocks)), drop=True)  # the oldest


def _plain(value):
    """An attribute value as JSON holds it."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _layout_digest(dims, shape, coords) -> str:
    """SHA-256 of what places each case in the store: dims, shape, every coordinate but the
    sleepers' positions (a changed track's, rewritten by ZarrStore.begin)."""
    h = hashlib.sha256(json.dumps({"dims": list(dims), "shape": list(shape)}).encode())
    for k in sorted(set(coords) - {"x_sleeper"}):
        cdims, values, _ = coords[k]
        values = np.asarray(values)
        h.update(json.dumps([k, list(cdims) if isinstance(cdims, tuple) else [cdims]]).encode())
        if values.dtype.kind in "OU":
            h.update(json.dumps([str(v) for v in values.ravel()]).encode())
        else:
            h.update(np.ascontiguousarray(values, float if values.dtype.kind == "f" else None).tobytes())
    return h.hexdigest()
