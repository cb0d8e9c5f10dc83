"""Sweeps: passages over tracks x profiles x speeds x seeds, and over any other option.

:func:`sweep` builds a :class:`railbook.engine.Grid` and runs it (:func:`railbook.engine.run`):
every value equals ``daf(simulate(...))`` of the same case. ``tracks``, ``profiles``,
``speeds`` and ``seeds`` are always dimensions (``track``, ``profile``, ``speed``,
``realization``); every other option of :func:`railbook.simulate` is accepted with its name,
and a list of values adds a dimension named after it (``model=["quarter_bogie", "car"]``,
``vehicle=[...]``, ``cars=[1, 2]``; for ``wheel_defects``, whose value is a list already, a
list of lists). With ``cache=DIR`` finished cases are kept in a cache folder
(:class:`railbook.cache.CacheFolder`): a killed sweep restarted computes only what is missing.
With ``store="sweep.zarr"`` the results go into one chunked Zarr store instead
(:class:`railbook.zarr_store.ZarrStore`, for sweeps of 10^4 to 10^5 cases): written by
regions as cases finish, resumable the same way, and the Dataset returned is the store's,
read lazily when it is large, so no record of the sweep is held in memory.
"""

from __future__ import annotations

import inspect
import sys

from . import options as _options
from ._version import __version__
from .parameters import as_dict

#: sweep arguments that are not passage options, in the order of 0.2's signature
_FIRST = ("tracks", "profiles", "speeds", "seeds", "model", "executor", "cache")
_DEFAULTS = {
    "tracks": ("ballast", "rheda2000", "aftrav"),
    "profiles": ("D1", "D2"),
    "speeds": range(200, 361, 20),
    "seeds": (1, 2, 3),
    "model": "quarter_bogie",
    "executor": None,
    "cache": None,
}
_SCHEDULING = {"progress": None, "jobs": None, "group_size": 16}
#: keyword-only arguments after the options: where the results go
_STORE = {"store": None}
_STUDY = {"parameters": None}


def _signature() -> inspect.Signature:
    P = inspect.Parameter
    params = [P(n, P.POSITIONAL_OR_KEYWORD, default=_DEFAULTS[n]) for n in _FIRST]
    for o in _options.OPTIONS:
        if o.name not in _options.PLURAL and o.name != "model":
            params.append(P(o.name, P.KEYWORD_ONLY, default=o.default))
    params += [P(n, P.KEYWORD_ONLY, default=v) for n, v in {**_STUDY, **_SCHEDULING, **_STORE}.items()]
    return inspect.Signature(params)


_SIG = _signature()


def _as_list(name, values) -> list:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        values = [values]
    values = list(values)
    if not values:
        raise ValueError(f"{name} = [] is not allowed; give at least one value")
    return values


def _is_dimension(option, value) -> bool:
    """Whether a sweep argument's value is a list of values (a dimension) of the option."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        return False
    if option.listed:  # a list of flats is one value; a list of lists is a dimension
        return len(value) > 0 and all(isinstance(v, (list, tuple)) for v in value)
    return True


def _label(name, value, checked):
    """The coordinate label of one option value."""
    if name == "track":
        return checked.name
    if name == "vehicle":
        return checked.name if not isinstance(checked, tuple) else "+".join(v.name for v in checked)
    if name == "wheel_defects":
        return "; ".join(d.label() for d in checked) or "none"
    if name == "profile" and not isinstance(value, str):
        return str(value.attrs.get("band", "user"))
    return checked


def _dimension(name, dim_name, values):
    option = _options.BY_NAME[name]
    what = _options.PLURAL.get(name, name)
    try:
        checked = [option.check(v) for v in values]
    except ValueError as exc:
        raise type(exc)(f"{what}: {exc}" if what != name else str(exc)) from None
    labels = [_label(name, v, c) for v, c in zip(values, checked)]
    from . import engine

    if len({engine._hashable(lab) for lab in labels}) != len(labels):
        if name == "track":
            raise ValueError(
                f"tracks = {labels!r}: track names must be distinct (give variants their own name)"
            )
        raise ValueError(f"{what} = {list(labels)!r} must be distinct")

    def apply(opts, value, _name=name):
        opts[_name] = value

    return engine.Dimension(
        dim_name,
        tuple(values),
        tuple(labels),
        apply,
        engine.meta_or_empty(dim_name),
        affects_track=name == "track",
    )


def sweep(*args, **kwargs):
    """Run passages over tracks x profiles x speeds x seeds (and any option given a list);
    DAFs, extremes, per-wheel DAFs and pad envelopes as a Dataset.

    Each case is the :class:`railbook.case.Case` that :func:`railbook.simulate` would run
    with the same arguments, so every value equals ``daf(simulate(...))`` of that case.
    Cases that share track, vehicle and speed run together on one worker (up to
    ``group_size`` of them: one factorisation), the longest first, those on the same rails
    (seeds) one after another, so that a worker computes each random profile once
    (railbook.engine.schedule; many such families: a worker takes a family whole,
    railbook.engine.tasks). Every case is built and checked before anything is computed.

    Parameters
    ----------
    tracks : iterable of str, Path or Track
        (distinct names) dimension ``track``
    profiles : iterable of {"D1", "D2", "smooth"} or profiles
        dimension ``profile``
    speeds : iterable of float
        [km/h] dimension ``speed``
    seeds : iterable of int
        realisations (the same seed is the same rail everywhere): dimension ``realization``
    model : str, or a list of them
        vehicle model; a list adds the dimension "model"
    executor : concurrent.futures.Executor, optional
        default: a local process pool (``dask.distributed.Client(...).get_executor()``
        runs the cases on a cluster)
    cache : str, Path or railbook.cache.CacheFolder, optional
        folder of finished cases (created if missing; a read-only folder is read, and refused
        if it lacks cases)
    store : str, Path or railbook.zarr_store.ZarrStore, optional
        a Zarr store (a folder, e.g. ``"sweep.zarr"``) that receives the results, written by
        regions as cases finish; a rerun computes only what it lacks, and the Dataset
        returned is the store's (lazily read when it is large). Instead of ``cache``; needs
        ``pip install 'railbook[zarr]'``. Open it later with ``xarray.open_zarr(path)``
    {options}
    parameters : dict, optional
        design studies: any numeric field of the track (or of one segment of a line), the
        rail, the slab, the vehicle or a wheel flat, by its name (prefixed where ambiguous:
        railbook.studies) to a list of values in SI or strings with units ("60 kN/mm"); each
        adds a dimension named after the field, its unit in the coordinate's attributes;
        every value gets a parameter file's checks before anything runs
    progress : bool or callable, optional
        progress bar on stderr (default: when stderr is a terminal), or a
        callback(done, total, cached)
    jobs : int, optional
        workers of the default process pool (default: all cores)
    group_size : int
        most cases a worker runs at once (1: each case on its own and sent on its own, the
        finest resume granularity; the default 16: a group's cases share their track's
        factorisation; realisations run as lanes of one loop, in blocks of
        railbook.engine.lane_blocks)

    Returns
    -------
    xarray.Dataset
        dims (track, profile, speed, realization[, model][, vehicle][, any option given a
        list]); variables railbook.engine.SUMMARY, and over (..., wheel) the per-wheel DAFs,
        over (..., sleeper) the largest force of every pad along the track; labels that do
        not vary as scalar coordinates; attrs: the parameters of every track and vehicle, and
        every option that no dimension varies, as given (``option.window``, ``option.run_in``,
        ...; the contact law, PSD, time step and elements per bay under their own names)
    """
    from . import engine
    from .cache import CacheFolder
    from .results import meta

    try:
        bound = _SIG.bind(*args, **kwargs)
    except TypeError as exc:
        raise TypeError(f"sweep(): {exc}") from None
    bound.apply_defaults()
    a = dict(bound.arguments)
    sched = {k: a.pop(k) for k in _SCHEDULING}
    parameters = a.pop("parameters")
    executor, cache, store_arg = a.pop("executor"), a.pop("cache"), a.pop("store")
    engine.check_run_arguments(executor, sched["jobs"], sched["progress"], sched["group_size"])
    if store_arg is not None and cache is not None:
        raise ValueError(
            f"store = {store_arg!r} is not allowed with cache = {cache!r}; give one of them (a Zarr store "
            "resumes by itself)"
        )
    dims = [
        _dimension("track", "track", _as_list("tracks", a.pop("tracks"))),
        _dimension("profile", "profile", _as_list("profiles", a.pop("profiles"))),
        _dimension("speed", "speed", _as_list("speeds", a.pop("speeds"))),
        _dimension("seed", "realization", _as_list("seeds", a.pop("seeds"))),
    ]
    fixed = {}
    for name, value in a.items():
        if _is_dimension(_options.BY_NAME[name], value):
            dims.append(_dimension(name, name, _as_list(name, value)))
        else:
            fixed[name] = value
    from .studies import dimensions

    dims += dimensions(parameters)  # after the track and vehicle are set: they change those
    if store_arg is not None:
        from .zarr_store import ZarrStore

        store = store_arg if isinstance(store_arg, ZarrStore) else ZarrStore(store_arg, "store")
    else:
        store = cache if isinstance(cache, CacheFolder) or cache is None else CacheFolder(cache, "cache")
    shown = sched["progress"]
    grid = engine.Grid(dims, fixed, progress=sys.stderr.isatty() if shown is None else shown)
    ds = engine.run(grid, store=store, executor=executor, **sched)
    ds["speed_of_max_daf_contact"] = (
        ds["daf_contact"].idxmax("speed").assign_attrs(meta("speed_of_max_daf_contact"))
    )
    ds["speed_of_max_daf_pad"] = ds["daf_pad"].idxmax("speed").assign_attrs(meta("speed_of_max_daf_pad"))
    first = grid.first()
    dt = fixed.get("dt")
    ds.attrs = {
        "model": ", ".join(map(str, _as_list("model", a["model"]))),
        "contact": first.contact,
        "vehicle": ", ".join(str(v) for v in ds["vehicle"].values.ravel()) if "vehicle" in ds.coords else "",
        "psd": first.psd,
        "time_step": "default" if dt is None or isinstance(dt, list) else float(dt),
        "elements_per_bay": first.elements_per_bay,
        "railbook_version": __version__,
        "title": "railbook sweep",
    }
    ds.attrs.update(engine.option_attrs(fixed))  # the options as given, that no dimension varies
    for idx in range(len(dims[0].values)):
        trk = grid.cases[(idx,) + (0,) * (len(dims) - 1)].track
        for k, v in as_dict(trk).items():
            if isinstance(v, (int, float, str)) and not isinstance(v, bool) and k != "length":
                ds.attrs[f"track[{trk.name}].{k}"] = v
    vehicles = {v.name: v for c in grid.cases.values() for v in c.vehicles}
    for name, veh in vehicles.items():
        prefix = f"vehicle[{name}]" if len(vehicles) > 1 else "vehicle"
        for k, v in as_dict(veh).items():
            if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                ds.attrs[f"{prefix}.{k}"] = v
    if hasattr(store, "annotate"):  # the store holds what the sweep returns
        store.annotate(ds)
    return ds


sweep.__signature__ = _SIG
sweep.__doc__ = inspect.cleandoc(sweep.__doc__).replace(
    "{options}",
    _options.parameter_docs(
        [o.name for o in _options.OPTIONS if o.name not in _options.PLURAL and o.name != "model"]
    )
    + "\n    (each: a list of values adds a dimension named after the option)",
)
