"""The case-grid engine: a grid of passages, run, cached, scheduled and labelled.

One engine serves :func:`railbook.sweep`, the explorer's sweep view and the notebooks:

- a :class:`Grid` is the product of its :class:`Dimension` s (each a list of values of one
  option or parameter field, with their coordinate labels) over fixed options; every case is
  built (railbook.make_case: every check) before anything runs;
- :func:`run` runs the cases that its store does not hold yet (railbook.cache.CacheFolder, a
  folder of JSON files keyed by case; railbook.zarr_store.ZarrStore, one chunked Zarr store
  addressed by the cases' places in the grid, written by regions as they finish; or any
  object with the interface :func:`run` describes), on any
  ``concurrent.futures.Executor`` (default: a local process pool whose workers die with this
  process), cases that share a factorisation together on one worker, the longest first,
  those on the same rails one after another (:func:`schedule`); identical cases (a smooth
  rail, any seed) run once; progress on stderr or to a callback;
- each case is reduced to its record (:func:`summarise`): the amplification factors and
  extremes (:data:`SUMMARY`), the per-wheel DAFs and the envelopes along the track
  (:data:`ARRAYS`); the grid's records become one xarray Dataset, dims the grid's dimensions
  (then ``wheel`` and ``sleeper`` for the arrays, padded with NaN where a case has fewer).
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .banded import LANE_WIDTH
from .base import checks
from .base.processes import available_cores, process_pool
from .case import Case, make_case
from .passage import run as run_passage
from .results import SUMMARY, daf_values, meta

#: the record's arrays and the dimension each runs along
ARRAYS = {
    "daf_contact_per_wheel": "wheel",
    "daf_primary_per_wheel": "wheel",
    "max_pad_force_along_track": "sleeper",
    "max_support_force_along_track": "sleeper",
    "max_rail_deflection_along_track": "sleeper",
}


def sleeper_index(case: Case) -> np.ndarray:
    """The integer index of every sleeper of a case's model: k of x = k * spacing on a
    uniform track (k = 0 at its centre); on a line its place in order, from 0 at its start."""
    from .layout import sleeper_positions
    from .line import Line

    if isinstance(case.track, Line):
        return np.arange(case.track.n_supports, dtype=np.int64)
    x = sleeper_positions(case.track)
    if case.report_length is not None:  # a model lengthened for the run-in: the route's only
        x = x[np.abs(x) <= 0.5 * case.report_length + 1e-9]
    return np.rint(x / case.track.sleeper_spacing).astype(np.int64)


def sleeper_x(case: Case) -> np.ndarray:
    """[m] the position of every sleeper of a case's model (railbook.engine.sleeper_index)."""
    from .line import Line

    if isinstance(case.track, Line):
        return case.track.x_sleepers
    return sleeper_index(case) * case.track.sleeper_spacing


def summarise(ds, case: Case) -> dict:
    """A passage's record: ``values`` (SUMMARY), ``arrays`` (ARRAYS) and ``sleeper0``, the
    index of its first sleeper."""
    values, per_wheel, _ = daf_values(ds)
    values = {k: float(values[k]) for k in SUMMARY}
    arrays = {k: (per_wheel[k] if along == "wheel" else ds[k].values).tolist() for k, along in ARRAYS.items()}
    return {"values": values, "arrays": arrays, "sleeper0": int(sleeper_index(case)[0])}


#: most cases sent to a worker at once (the default group_size): those of a group share
#: their track model's factorisation; also the most realisations run as lanes of one loop
MAX_LANES = LANE_WIDTH
#: fewest realisations a sweep integrates together as lanes of one loop
#: (railbook.passage.run_lanes, bit-identical to one at a time): a worker's realisations run in
#: blocks of at most MAX_LANES, as equal in size as they can be, and a block smaller than
#: LANE_MIN one passage at a time. What lanes share is a passage's own work (its windows'
#: systems, the static start, the wheels' influence columns) and the vectorised loops over
#: them (railbook.banded.free_load_lanes and free_solve_lanes, the envelopes); the rest of
#: the step runs lane by lane. On the 2-core machine (ballast, D2, 360 km/h, with the run-in,
#: on windows), a lane costs 1.05, 0.74, 0.57, 0.53, 0.35, 0.40 and 0.27x a passage alone in
#: blocks of 2, 3, 4, 5, 8, 10 and 16 (the best of 4 in one process)
LANE_MIN = 3


def lane_blocks(idx, most=None, least=None) -> list:
    """The blocks of ``idx`` (the indices of realisations) run as lanes: ceil(n / most) blocks
    of equal size or one less, each of at least ``least`` (default LANE_MIN; ``most``:
    MAX_LANES), the others split into blocks of one."""
    most = MAX_LANES if most is None else most
    least = LANE_MIN if least is None else least
    idx = list(idx)
    k = -(-len(idx) // most)  # ceil
    parts, j = [], 0
    for b in range(k):
        size = len(idx) // k + (1 if b < len(idx) % k else 0)
        part, j = idx[j : j + size], j + size
        parts += [part] if len(part) >= least else [[i] for i in part]
    return parts


def run_case(case: Case) -> dict:
    """Worker: one passage reduced to its record (top level, so it pickles)."""
    return summarise(run_passage(case), case)


def run_group(cases: list) -> list:
    """Worker: several cases that share track, vehicle and time step (one factorisation);
    those that differ only in their rail run together, as lanes of one loop (in blocks of
    :func:`lane_blocks`)."""
    from .passage import lane_key, run_lanes

    out = [None] * len(cases)
    by_lane = {}
    for i, c in enumerate(cases):
        by_lane.setdefault(lane_key(c), []).append(i)
    for idx in by_lane.values():
        for part in lane_blocks(idx):
            for i, ds in zip(part, run_lanes([cases[i] for i in part])):
                out[i] = summarise(ds, cases[i])
    return out


def run_groups(groups: list) -> list:
    """Worker: the groups of a task (:func:`tasks`), :func:`run_group` each, in order."""
    return [run_group(cases) for cases in groups]


def _groups(todo, group_size: int) -> list:
    """The work sent to the workers: ``todo``'s items (idxs, key, case) in groups of at most
    ``group_size`` that share their track's factorisation (group_key); realisations that can
    run as lanes (passage.lane_key) in blocks of lane_blocks of their own, the rest together."""
    from .passage import lane_key

    by_group, groups = {}, []
    for item in todo:
        by_group.setdefault(group_key(item[2]), []).append(item)
    for g in by_group.values():
        by_lane, singles = {}, []
        for item in g:
            by_lane.setdefault(lane_key(item[2]), []).append(item)
        for items in by_lane.values():
            for part in lane_blocks(range(len(items)), most=min(group_size, MAX_LANES)):
                if len(part) > 1:
                    groups.append([items[i] for i in part])
                else:
                    singles.append(items[part[0]])
        groups += [singles[i : i + group_size] for i in range(0, len(singles), group_size)]
    return groups


def _rails(group) -> tuple:
    """The rails a group's passages run on (profile, seed, psd of each), as a sorted tuple."""
    return tuple(sorted({(c.profile, c.seed, c.psd) for _, _, c in group}, key=repr))


def schedule(groups) -> list:
    """The order the groups are sent to the workers in: the groups that run on the same rails
    (the same realisations at other speeds or on other tracks) one after another, the
    costliest of them first (railbook.engine.cost), and these families by their costliest
    group, so that the costliest group of all goes first and the last ones are short (a
    family of many cheap groups may still follow a costlier group alone).

    A worker keeps the random profiles it has computed (railbook.passage._random_span, the
    last 32), so that its groups on the same rails compute each profile once: the profile's
    synthesis (an FFT of 2^20 points for the paper's D2) costs about as much as a lane's
    passage. Sent by cost alone, the blocks of the same seeds at 9 speeds were sent far apart
    and each computed its profiles anew. The order changes no result.
    """
    families = {}
    for g in groups:
        families.setdefault(_rails(g), []).append(g)

    def total(g):
        return sum(cost(item[2]) for item in g)

    ordered = sorted(families.values(), key=lambda gs: -max(map(total, gs)))
    return [g for gs in ordered for g in sorted(gs, key=lambda g: -total(g))]


#: a family of groups on the same rails (:func:`schedule`) goes to one worker whole where
#: there are at least this many families per worker (:func:`tasks`)
FAMILIES_PER_WORKER = 4


def tasks(groups, workers: int, group_size: int) -> list:
    """The tasks sent to the workers, in :func:`schedule`'s order: lists of groups.

    Where there are at least FAMILIES_PER_WORKER families of groups on the same rails per
    worker (10^4 realisations: 70 families of 9 speeds) and groups of more than one case, a
    family is one task, so that only one worker computes its random profiles. Groups sent one
    by one, a family's went to both of two workers in turn, and each computed every profile
    of it: some 50 of the 660 core-seconds of 10^4 realisations of D2 (1112 profiles, an FFT
    of 2^20 points, 45 ms each). With fewer families (Table 7: one, its 27 groups on the same
    10 rails) the groups go one by one, which keeps the workers equally busy. The tasks
    change no result; a task's records come back when it is done, so an interruption loses
    at most the family each worker is running (10^4 realisations: 5-10 s of work).
    """
    families = {}
    for g in groups:  # a dict keeps the order of first sight: schedule's families, in order
        families.setdefault(_rails(g), []).append(g)
    if group_size == 1 or len(families) < FAMILIES_PER_WORKER * workers:
        return [[g] for g in groups]
    return list(families.values())


def group_key(case: Case) -> tuple:
    """Cases with equal keys share their track model's factorisation."""
    return (case.track, case.model, case.vehicles, case.dt, case.elements_per_bay, case.x_start, case.x_end)


def cost(case: Case) -> float:
    """A rough cost estimate of a case (steps x DOFs), for scheduling the longest first."""
    return case.n_steps * case.track.length / case.track.sleeper_spacing * (4 if case.track.is_slab else 2.5)


# --- the grid ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Dimension:
    """One dimension of a grid.

    Attributes
    ----------
    name : str  the dimension's name (an option's, or a parameter field's)
    values : tuple  the values, as the option takes them
    labels : tuple  their coordinate labels (numbers or strings)
    apply : callable  (options dict, value) -> None: puts a value into a case's options
    attrs : dict  the coordinate's attrs (units, long_name)
    affects_track : bool  the value changes the track's sleepers (their positions)
    """

    name: str
    values: tuple
    labels: tuple
    apply: Callable
    attrs: dict = field(default_factory=dict)
    affects_track: bool = False

    def __post_init__(self):
        if not self.values:
            raise ValueError(f"{self.name} = [] is not allowed; give at least one value")
        if len(set(map(_hashable, self.labels))) != len(self.labels):
            raise ValueError(f"{self.name} = {list(self.labels)!r} must be distinct")


def _hashable(label):
    return label if isinstance(label, (str, int, float)) else repr(label)


def option_dimension(name: str, values, labels=None, attrs=None, affects_track=False) -> Dimension:
    """A dimension over the values of one passage option."""

    def apply(opts, value, _name=name):
        opts[_name] = value

    values = tuple(values)
    labels = tuple(labels) if labels is not None else tuple(values)
    return Dimension(name, values, labels, apply, dict(attrs or meta_or_empty(name)), affects_track)


def meta_or_empty(name: str) -> dict:
    try:
        return meta(name)
    except KeyError:
        return {}


#: a grid of this many cases or more shows a bar while its cases are built, every so many
GRID_BAR = 2000


#: the options that a sweep's attrs hold under names of their own (railbook.sweep: "model",
#: "contact", "psd", "time_step", "elements_per_bay"; the vehicle by its parameters)
NAMED_IN_ATTRS = ("model", "contact", "psd", "dt", "elements_per_bay", "vehicle")


def option_attrs(options: dict) -> dict:
    """``option.<name>`` attrs of a grid's fixed options (those no dimension varies), as given,
    but those of :data:`NAMED_IN_ATTRS`: numbers as they are, text too, anything else (None,
    booleans, tuples) as Python writes it, so that netCDF and Zarr keep them.

    Examples
    --------
    >>> option_attrs({"window": "auto", "run_in": 0.0, "x_start": None, "contact": "hertz"})
    {'option.window': 'auto', 'option.run_in': 0.0, 'option.x_start': 'None'}
    """

    def plain(value):
        number = isinstance(value, (int, float, np.integer, np.floating))
        if number and not isinstance(value, (bool, np.bool_)):
            return value.item() if isinstance(value, np.generic) else value
        return value if isinstance(value, str) else repr(value)

    return {f"option.{k}": plain(v) for k, v in options.items() if k not in NAMED_IN_ATTRS}


class Grid:
    """The cases of the product of ``dims`` over the fixed ``options``, built and checked.

    Parameters
    ----------
    dims : sequence of Dimension
    options : dict  passage options shared by every case (railbook.options)
    """

    def __init__(self, dims, options: dict | None = None, progress=False):
        self.dims = tuple(dims)
        names = [d.name for d in self.dims]
        if len(set(names)) != len(names):
            raise ValueError(f"dimensions {names!r} must be distinct")
        self.options = dict(options or {})
        self.shape = tuple(len(d.values) for d in self.dims)
        self.cases = {}
        # a large grid's cases take a while to build (some 0.25 ms each): a bar on stderr
        # (``progress`` True; a callback counts the passages only)
        show = progress is True or (isinstance(progress, np.bool_) and bool(progress))
        big = show and self.size >= GRID_BAR
        bar = Progress(self.size, 0, True, label="building cases", cached_part=False) if big else None
        for k, idx in enumerate(itertools.product(*(range(n) for n in self.shape))):
            opts = dict(self.options)
            for d, i in zip(self.dims, idx):
                d.apply(opts, d.values[i])
            self.cases[idx] = make_case(**opts)
            if bar is not None and (k + 1) % GRID_BAR == 0:
                bar.set(k + 1)
        if bar is not None and self.size % GRID_BAR:
            bar.set(self.size)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def first(self) -> Case:
        return next(iter(self.cases.values()))


# --- progress ---------------------------------------------------------------------------------
class Progress:
    """A one-line progress bar on stderr (``show``), or a callback(done, total, cached)."""

    def __init__(self, total, cached, show, label="sweep", cached_part=True):
        self.total, self.done, self.cached = total, cached, cached
        self.cached_part = cached_part  # "(n cached)" in the line
        self.callback = show if callable(show) else None
        self.enabled = bool(show) and self.callback is None
        self.label = label
        self.t0 = time.perf_counter()
        self._show()

    def step(self):
        self.done += 1
        self._show()

    def set(self, done):
        """Show ``done`` of the total."""
        self.done = done
        self._show()

    def _show(self):
        if self.callback is not None:
            self.callback(self.done, self.total, self.cached)
            return
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        new = self.done - self.cached
        left = self.total - self.done
        eta = el / new * left if new else float("nan")
        width = 30
        fill = int(width * self.done / max(self.total, 1))
        eta_s = f"{eta:5.0f}s" if math.isfinite(eta) else "    ?"
        try:
            sys.stderr.write(
                f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} "
                + (f"({self.cached} cached) " if self.cached_part else "")
                + f"{el:5.0f}s elapsed, eta {eta_s}"
            )
            if self.done >= self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        except (OSError, ValueError):  # stderr closed or a broken pipe: the work goes on
            self.enabled = False


# --- running ------------------------------------------------------------------------------------
def check_run_arguments(executor, jobs, progress, group_size) -> int:
    """The checks of :func:`run`'s scheduling arguments; returns the number of workers."""
    max_jobs = 4 * available_cores()
    if jobs is not None:
        checks.integer(
            "jobs",
            jobs,
            1,
            max_jobs,
            f"an integer in [1, {max_jobs}] (4 x the {available_cores()} cores here: each worker is a "
            "process of its own)",
        )
    checks.integer("group_size", group_size, 1, 1000)
    if executor is not None and not isinstance(executor, cf.Executor):
        checks.refuse("executor", executor, "a concurrent.futures.Executor or None")
    if executor is not None and jobs is not None:
        checks.refuse("jobs", jobs, "None with an executor (its workers are the executor's)")
    if progress is not None and not callable(progress) and not isinstance(progress, (bool, np.bool_)):
        checks.refuse("progress", progress, "True, False, None or a callable(done, total, cached)")
    return int(jobs) if jobs else available_cores()


def run(grid: Grid, store=None, executor=None, jobs=None, progress=None, group_size=MAX_LANES, stop=None):
    """Run the cases of a grid that the store does not hold; the grid's records as a Dataset.

    Parameters
    ----------
    grid : Grid
    store : railbook.cache.CacheFolder, railbook.zarr_store.ZarrStore or None  finished cases
        are read from and kept there: any object with ``get(key, index)`` -> record or None
        and ``put(key, case, record, index)``, ``index`` the case's place in the grid (a
        tuple); optionally ``begin(grid)``, called first (a store addressed by index creates
        its arrays there), ``refuse_missing(missing, total)``, called before anything is
        computed, and ``end()``, called last whatever happened (flush what is buffered). A
        store that also has ``has(key, index)`` -> bool and ``dataset()`` keeps the records
        itself: the engine asks it only whether a case is done, holds no record in memory
        and returns its ``dataset()``
    executor : concurrent.futures.Executor, optional  default: a local process pool
    jobs : int, optional  workers of the default pool (default: all cores)
    progress : bool, callable or None  progress bar on stderr (None: when stderr is a
        terminal), or a callback(done, total, cached)
    group_size : int  most cases of a group, which a worker runs at once (1: each case on
        its own and sent on its own, the finest resume granularity; default MAX_LANES: a
        group's cases share their track's factorisation, and realisations run as lanes of one
        loop: lane_blocks); where many families of groups run on the same rails, a worker
        takes a family's groups together (:func:`tasks`)
    stop : threading.Event, optional  set it to stop: cases not started are cancelled, the
        finished ones kept; run then raises KeyboardInterrupt

    Returns
    -------
    xarray.Dataset  see :func:`to_dataset` (a store's ``dataset()``, where it has one)
    """
    workers = check_run_arguments(executor, jobs, progress, group_size)
    if store is not None and hasattr(store, "begin"):
        store.begin(grid)
    try:
        return _run(grid, store, executor, workers, progress, group_size, stop)
    finally:
        if store is not None and hasattr(store, "end"):
            store.end()


def _run(grid, store, executor, workers, progress, group_size, stop):
    """The body of :func:`run`, between the store's begin() and end()."""
    own = store is not None and hasattr(store, "dataset") and hasattr(store, "has")
    records = {}
    pending = {}  # key -> (case, [indices]): identical cases run once
    found = {}  # key -> its record (own: an index where the store holds it)
    for idx, case in grid.cases.items():
        key = case.key()
        if own:  # the store keeps the records: only whether it holds this one
            if store.has(key, idx):
                found.setdefault(key, idx)
            else:
                pending.setdefault(key, (case, []))[1].append(idx)
            continue
        if key in pending:
            pending[key][1].append(idx)
            continue
        if key not in found and store is not None:
            rec = store.get(key, idx)
            if rec is not None:
                found[key] = rec
        if key in found:
            records[idx] = found[key]
        else:
            pending[key] = (case, [idx])
    if own:  # an identical case done at another place in the grid: copied, not computed
        for key in [k for k in pending if k in found]:
            case, idxs = pending.pop(key)
            rec = store.get(key, found[key])
            for idx in idxs:
                store.put(key, case, rec, idx)
    todo = [(idxs, key, case) for key, (case, idxs) in pending.items()]
    if own and hasattr(store, "forget"):  # cases done with other keys: cleared before computing
        store.forget([idx for idxs, _, _ in todo for idx in idxs])
    if store is not None and hasattr(store, "refuse_missing"):
        store.refuse_missing(len(todo), len(todo) + len(found))
    show = sys.stderr.isatty() if progress is None else progress
    bar = Progress(len(todo) + len(found), len(found), show)

    def record(idxs, key, case, rec):
        if not own:
            for idx in idxs:
                records[idx] = rec
        if store is not None:
            for idx in idxs:
                store.put(key, case, rec, idx)
        bar.step()

    groups = schedule(_groups(todo, int(group_size)))
    if todo and executor is None and (workers == 1 or len(groups) == 1):
        for g in groups:  # in this process, each group kept as soon as it is done
            if stop is not None and stop.is_set():
                raise KeyboardInterrupt("stopped")
            for (idxs, key, case), rec in zip(g, run_group([item[2] for item in g])):
                record(idxs, key, case, rec)
    elif todo:
        pool = None
        if executor is None:
            pool = executor = process_pool(min(workers, len(groups)))
        try:
            try:
                futures = {
                    executor.submit(run_groups, [[item[2] for item in g] for g in task]): task
                    for task in tasks(groups, workers, int(group_size))
                }
            except RuntimeError as exc:  # an executor shut down takes no work
                checks.refuse("executor", executor, f"an executor that takes work (it says: {exc})")
            pending_f = set(futures)
            while pending_f:
                done, pending_f = cf.wait(pending_f, timeout=0.2, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    for g, recs in zip(futures[fut], fut.result()):
                        for (idxs, key, case), rec in zip(g, recs):
                            record(idxs, key, case, rec)
                if stop is not None and stop.is_set():
                    for fut in pending_f:
                        fut.cancel()
                    raise KeyboardInterrupt("stopped")
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
    return store.dataset() if own else to_dataset(grid, records)


def to_dataset(grid: Grid, records: dict):
    """The Dataset of a grid's records.

    Variables: SUMMARY over the grid's dims; the per-wheel DAFs over (..., wheel), the
    envelopes along the track over (..., sleeper); coordinates: each dimension's labels,
    ``wheel`` (0 = leading), ``sleeper`` (index k of x = k * spacing) and ``x_sleeper`` over
    the dimensions that change the track and ``sleeper``; the labels that are the same for
    every case (contact, cars, ...) as scalar coordinates.
    """
    import xarray as xr

    dims = tuple(d.name for d in grid.dims)
    shape = grid.shape
    out = {k: np.full(shape, np.nan) for k in SUMMARY}
    n_wheel = max(len(r["arrays"]["daf_contact_per_wheel"]) for r in records.values())
    lo = min(r["sleeper0"] for r in records.values())
    hi = max(r["sleeper0"] + len(r["arrays"]["max_pad_force_along_track"]) for r in records.values())
    arrays = {
        k: np.full(shape + ((n_wheel,) if along == "wheel" else (hi - lo,)), np.nan)
        for k, along in ARRAYS.items()
    }
    for idx, r in records.items():
        for k in SUMMARY:
            out[k][idx] = r["values"][k]
        for k, along in ARRAYS.items():
            a = np.asarray(r["arrays"][k], float)
            start = 0 if along == "wheel" else r["sleeper0"] - lo
            arrays[k][idx + (slice(start, start + len(a)),)] = a
    variables = {k: (dims, out[k], meta(k)) for k in SUMMARY}
    for k, along in ARRAYS.items():
        variables[k] = (dims + (along,), arrays[k], meta(k))
    return xr.Dataset(variables, coords=coordinates(grid, n_wheel, lo, hi))


def extent(grid: Grid) -> tuple:
    """(wheels, first sleeper, last sleeper + 1) of the records of a grid's cases, from the
    cases alone (railbook.engine.sleeper_index; one vehicle model and one track of each)."""
    wheels = {}
    sleepers = {}
    for case in grid.cases.values():
        vkey = (case.model, case.vehicles)
        if vkey not in wheels:
            wheels[vkey] = case.vehicle_model().n_wheels
        if case.track not in sleepers:
            k = sleeper_index(case)
            sleepers[case.track] = (int(k[0]), int(k[-1]) + 1)
    return (
        max(wheels.values()),
        min(a for a, _ in sleepers.values()),
        max(b for _, b in sleepers.values()),
    )


def coordinates(grid: Grid, n_wheel: int, lo: int, hi: int) -> dict:
    """The coordinates of a grid's Dataset (see :func:`to_dataset`) for ``n_wheel`` wheels
    and the sleepers lo ... hi - 1."""
    dims = tuple(d.name for d in grid.dims)
    coords = {d.name: (d.name, _coord(d.labels), d.attrs) for d in grid.dims}
    coords["wheel"] = ("wheel", np.arange(n_wheel), meta("wheel"))
    coords["sleeper"] = ("sleeper", np.arange(lo, hi), meta("sleeper"))
    tdims = [d for d in grid.dims if d.affects_track]
    x = np.full(tuple(len(d.values) for d in tdims) + (hi - lo,), np.nan)
    for sub in itertools.product(*(range(len(d.values)) for d in tdims)):
        idx = tuple(sub[tdims.index(d)] if d in tdims else 0 for d in grid.dims)
        case = grid.cases[idx]
        k = sleeper_index(case)
        x[sub + (slice(k[0] - lo, k[-1] - lo + 1),)] = sleeper_x(case)
    coords["x_sleeper"] = (tuple(d.name for d in tdims) + ("sleeper",), x, meta("x_sleeper"))
    labels = [c.labels() for c in grid.cases.values()]
    for k in labels[0]:
        if k not in dims and all(lab[k] == labels[0][k] for lab in labels):
            coords[k] = ((), np.asarray(labels[0][k]), meta_or_empty(k))
    return coords


def _coord(labels):
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in labels):
        return np.asarray(labels, np.int64)
    if all(checks.is_number(v) for v in labels):
        return np.asarray(labels, float)
    return np.asarray([str(v) for v in labels], dtype=object)
