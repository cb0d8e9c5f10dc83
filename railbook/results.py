"""Labelled results: the xarray Dataset of a passage and its dynamic amplification factors.

numpy arrays come in, labels (dims, coords, units, long names, attrs) are added here only.
Every variable and coordinate railbook writes takes its units and long name from one table,
:data:`VARIABLES`. A passage and its DAFs carry the run's labels (track, profile, speed,
realization, vehicle, model, contact) as scalar coordinates, so ``xr.concat`` of passages
along ``speed`` or ``track`` gives the layout of a sweep.
"""

from __future__ import annotations

import numpy as np

from ._version import __version__
from .base.defaults import DAF_WINDOW, RAMP_LENGTH
from .parameters import Track, as_dict

#: units and long name of every variable and coordinate railbook writes
VARIABLES = {
    # time histories of a passage
    "contact_force": ("N", "wheel-rail contact force"),
    "primary_suspension_force": ("N", "primary suspension force"),
    "pad_force": ("N", "railpad force"),
    "rail_deflection": ("m", "rail deflection at the model centre (positive down)"),
    "wheel_displacement": ("m", "wheel displacement (positive down)"),
    "irregularity_at_wheel": ("m", "irregularity under the wheel, ramped in (positive = dip)"),
    "contact_loss_time": ("s", "time without wheel-rail contact"),
    # amplification factors and extremes (daf(), sweep())
    "daf_contact": ("1", "dynamic amplification factor of the contact force"),
    "daf_pad": ("1", "dynamic amplification factor of the railpad force"),
    "daf_primary": ("1", "dynamic amplification factor of the primary suspension force"),
    "max_contact_force": ("N", "maximum contact force"),
    "min_contact_force": ("N", "minimum contact force"),
    "max_pad_force": ("N", "maximum railpad force"),
    "max_primary_suspension_force": ("N", "maximum primary suspension force"),
    "speed_of_max_daf_contact": ("km/h", "speed of the largest contact DAF"),
    "speed_of_max_daf_pad": ("km/h", "speed of the largest pad DAF"),
    "daf_contact_per_wheel": ("1", "dynamic amplification factor of the contact force of each wheel"),
    "daf_primary_per_wheel": (
        "1",
        "dynamic amplification factor of the primary suspension force of each wheel",
    ),
    "max_pad_force_along_track": ("N", "largest force of every railpad along the track during the passage"),
    "max_support_force_along_track": (
        "N",
        "largest force of every support below the rail seat (sleeper on ballast, slab on its platform) "
        "during the passage",
    ),
    "max_rail_deflection_along_track": ("m", "largest rail deflection at every sleeper during the passage"),
    "static_pad_force_along_track": (
        "N",
        "static envelope of the train over every railpad (the local segment's uniform track)",
    ),
    "static_support_force_along_track": (
        "N",
        "static envelope of the train over every support (the local segment's uniform track)",
    ),
    "daf_pad_along_track": ("1", "dynamic amplification factor of every railpad along the track"),
    "daf_support_along_track": ("1", "dynamic amplification factor of every support along the track"),
    "daf_pad_single_wheel": (
        "1",
        "dynamic amplification factor of the railpad force over one wheel's static pad force (the paper's)",
    ),
    "static_contact_force": ("N", "static wheel load F0"),
    "static_primary_suspension_force": ("N", "static primary suspension force"),
    # coordinates
    "time": ("s", "time"),
    "wheel": ("1", "wheel (0 = leading)"),
    "pad": ("1", "pad number from the model centre"),
    "x_wheel": ("m", "wheel position from the model centre"),
    "x_pad": ("m", "pad position from the model centre"),
    "sleeper": ("1", "pad (sleeper) along the track"),
    "x_sleeper": ("m", "pad (sleeper) position from the model centre"),
    "track": ("", "track type"),
    "profile": ("", "irregularity profile"),
    "speed": ("km/h", "train speed"),
    "realization": ("1", "realisation (random seed of the profile)"),
    "vehicle": ("", "vehicle parameter set"),
    "model": ("", "vehicle model"),
    "contact": ("", "wheel-rail contact law"),
    "cars": ("1", "number of cars"),
}
#: the per-passage summary of daf(), which is also what a sweep holds per case
SUMMARY = (
    "daf_contact",
    "daf_pad",
    "daf_pad_single_wheel",
    "daf_primary",
    "max_contact_force",
    "min_contact_force",
    "max_pad_force",
    "max_primary_suspension_force",
    "contact_loss_time",
)
#: the labels of a run, scalar coordinates of a passage and dimensions of a sweep
LABELS = ("track", "profile", "speed", "realization", "vehicle", "model", "contact", "cars")


def meta(name: str) -> dict:
    """attrs {units, long_name} of a variable or coordinate from :data:`VARIABLES`."""
    units, long_name = VARIABLES[name]
    return {"units": units, "long_name": long_name}


def var(name, dims, data):
    """(dims, data, attrs) of a variable, its attrs from the table."""
    return (dims, np.asarray(data), meta(name))


def label_coords(labels: dict) -> dict:
    """Scalar coordinates of a run's labels (see :data:`LABELS`)."""
    return {k: ((), np.asarray(v), meta(k)) for k, v in labels.items()}


def _attr_safe(v):
    """netCDF-safe attribute value (no bool, no None)."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if v is None:
        return ""
    return v


def passage_dataset(case, vm, time, x_wheel, irregularity, out, x_sleepers, monitored, statics, wall_time):
    """The Dataset of one passage (docs/api.md) from the integrator's arrays.

    Parameters
    ----------
    case : railbook.case.Case
    vm : railbook.vehicle.VehicleModel
    time : ndarray  [s]
    x_wheel, irregularity : ndarray (wheel, time)  [m]
    out : railbook.integration.Outputs
    x_sleepers : ndarray  [m]  positions of every pad along the track
    monitored : ndarray of int  indices of the monitored pads among them
    statics : (float, ndarray, ndarray)  [N]  the static force of the central pad with the
        heaviest wheel right above it (the paper's reference), and per support the static
        envelope of the train over its pad and over the support (railbook.statics)
    wall_time : float  [s]
    """
    import xarray as xr

    static_pad_force, static_pad, static_support = statics
    nw = x_wheel.shape[0]
    dt_arr = np.diff(time, prepend=time[0])
    lost = out.contact_force <= 0.0
    loss_time = (lost * dt_arr[None, :]).sum(axis=1)
    x_pad = x_sleepers[monitored]
    ds = xr.Dataset(
        {
            "contact_force": var("contact_force", ("wheel", "time"), out.contact_force),
            "primary_suspension_force": var("primary_suspension_force", ("wheel", "time"), out.primary_force),
            "pad_force": var("pad_force", ("pad", "time"), out.pad_force),
            "rail_deflection": var("rail_deflection", ("time",), out.rail_deflection),
            "wheel_displacement": var("wheel_displacement", ("wheel", "time"), out.wheel_displacement),
            "irregularity_at_wheel": var("irregularity_at_wheel", ("wheel", "time"), irregularity),
            "contact_loss_time": var("contact_loss_time", ("wheel",), loss_time),
            "max_pad_force_along_track": var(
                "max_pad_force_along_track", ("sleeper",), out.pad_force_envelope
            ),
            "max_support_force_along_track": var(
                "max_support_force_along_track", ("sleeper",), out.support_force_envelope
            ),
            "max_rail_deflection_along_track": var(
                "max_rail_deflection_along_track", ("sleeper",), out.rail_deflection_envelope
            ),
            "static_pad_force_along_track": var("static_pad_force_along_track", ("sleeper",), static_pad),
            "static_support_force_along_track": var(
                "static_support_force_along_track", ("sleeper",), static_support
            ),
            "static_contact_force": var("static_contact_force", ("wheel",), vm.static_wheel_loads),
            "static_primary_suspension_force": var(
                "static_primary_suspension_force", ("wheel",), vm.static_primary_forces
            ),
        },
        coords={
            "time": var("time", ("time",), time),
            "wheel": var("wheel", ("wheel",), np.arange(nw)),
            "pad": var("pad", ("pad",), np.arange(-(len(x_pad) // 2), len(x_pad) - len(x_pad) // 2)),
            "x_wheel": var("x_wheel", ("wheel", "time"), x_wheel),
            "x_pad": var("x_pad", ("pad",), x_pad),
            "x_sleeper": var("x_sleeper", ("sleeper",), x_sleepers),
            **label_coords(case.labels()),
        },
    )
    attrs = {
        "track": case.track.name,
        "model": case.model,
        "vehicle": case.vehicle_label(),
        "speed": case.speed,
        "speed_units": "km/h",
        "profile": case.profile,
        "seed": case.seed,
        "contact": case.contact,
        "psd": case.psd,
        "cars": case.cars,
        "static_contact_force": float(vm.static_wheel_loads[0]),
        "static_primary_suspension_force": float(vm.static_primary_forces[0]),
        "static_pad_force": float(static_pad_force),
        "time_step": case.dt,
        "elements_per_bay": case.elements_per_bay,
        "element_correction": int(case.element_correction),
        "contact_lost": int(lost[:, 1:].any()),
        "contact_input": case.contact_input,
        "run_in": float(case.run_in),
        "railbook_version": __version__,
        "wall_time": float(wall_time),
    }
    if not isinstance(case.track, Track):  # a line: the DAF window is the route after the ramp
        attrs["daf_window_start"] = max(RAMP_LENGTH - float(case.run_in), 0.0)
    if case.wheel_defects:
        attrs["wheel_defects"] = "; ".join(d.label() for d in case.wheel_defects)
    attrs.update({f"track.{k}": _attr_safe(v) for k, v in as_dict(case.track).items()})
    for i, veh in enumerate(case.vehicles):
        prefix = "vehicle" if case.cars == 1 else f"vehicle[{i + 1}]"
        attrs.update({f"{prefix}.{k}": _attr_safe(v) for k, v in as_dict(veh).items()})
    ds.attrs.update(attrs)
    return ds


def daf(ds, window: float = DAF_WINDOW):
    """Dynamic amplification factors of a passage (docs/model.md), overall, per wheel and
    along the track.

    DAF_contact = max contact force / F0 and DAF_primary = max primary force / (m_b + m_c) g,
    both while the wheel is within the DAF window (each wheel its own F0); DAF_pad = max over
    the passage and the monitored pads / the static envelope of the same train over the
    central monitored pad (railbook.statics: for one wheel, the paper's F0 standing above
    it); ``daf_pad_single_wheel`` divides by that single-wheel value for every model (the
    paper's definition, which reads the static relief of a pad by a neighbouring wheel as
    dynamics). Along the track, every pad's and support's largest force over its static
    envelope (the local segment's, on a line).

    The DAF window: the wheel within +-``window`` of the model centre on a uniform track;
    on a line, each wheel from the end of its irregularity's ramp-in (RAMP_LENGTH after its
    start) to the end of the passage (``window`` is then not used).

    Parameters
    ----------
    ds : xarray.Dataset
        from :func:`railbook.simulate`
    window : float
        [m] > 0

    Returns
    -------
    xarray.Dataset
        daf_contact, daf_pad, daf_primary [-] (the largest over the wheels), the extremes
        they come from, the longest time without contact (over the wheels), per wheel
        daf_contact_per_wheel, daf_primary_per_wheel, and along the track
        daf_pad_along_track, daf_support_along_track; with the passage's labels as scalar
        coordinates
    """
    import xarray as xr

    if not isinstance(ds, xr.Dataset) or "time" not in ds.dims or "x_wheel" not in ds.coords:
        raise ValueError(
            f"ds = {type(ds).__name__} is not allowed; it must be the Dataset of one "
            "passage from railbook.simulate() (a sweep already holds its DAFs)"
        )
    if (
        isinstance(window, (bool, np.bool_))
        or not isinstance(window, (int, float, np.integer, np.floating))
        or not np.isfinite(window)
        or window <= 0
    ):
        raise ValueError(f"window = {window!r} m is not allowed; it must be a number > 0 [m]")
    values, per_wheel, along = daf_values(ds, window)
    out = xr.Dataset(
        {k: var(k, (), v) for k, v in values.items()},
        coords={k: ds.coords[k] for k in LABELS if k in ds.coords},
    )
    for k, v in per_wheel.items():
        out[k] = var(k, ("wheel",), v)
    for k, v in along.items():
        out[k] = var(k, ("sleeper",), v)
    if along:
        out = out.assign_coords(x_sleeper=ds["x_sleeper"])
    out = out.assign_coords(wheel=ds["wheel"])
    out.attrs = {k: ds.attrs[k] for k in ("track", "model", "speed", "profile", "seed", "contact")}
    return out


def daf_values(ds, window: float = DAF_WINDOW):
    """The numbers of :func:`daf` as numpy: (values, per wheel, along the track), dicts of
    floats [-] or [N], [s] and of arrays over wheel and sleeper; ``ds`` a passage's Dataset,
    ``window`` [m] a number > 0, as :func:`daf` checks them (railbook.engine.summarise, which
    needs no Dataset of them, passes a passage's own and the default window)."""
    a = ds.attrs
    if "daf_window_start" in a:  # a line: from the end of the ramp-in to the end
        x = ds["x_wheel"].values
        inside = (x >= x[:, :1] + float(a["daf_window_start"])) & (x <= x[:, -1:])
    else:
        inside = np.abs(ds["x_wheel"].values) <= window
    if not bool(inside.any(axis=1).all()):
        raise ValueError(
            f"window = {window!r} m is not allowed: not every wheel is within it during the passage"
        )
    if "static_contact_force" in ds.data_vars:  # railbook >= 0.2: per wheel
        f0 = ds["static_contact_force"].values
        p0 = ds["static_primary_suspension_force"].values
    else:
        f0 = np.full(ds.sizes["wheel"], a["static_contact_force"])
        p0 = np.full(ds.sizes["wheel"], a["static_primary_suspension_force"])
    cf = np.where(inside, ds["contact_force"].values, np.nan)
    pf = np.where(inside, ds["primary_suspension_force"].values, np.nan)
    with np.errstate(invalid="ignore"):
        f_wheel = np.nanmax(cf, axis=1)
        p_wheel = np.nanmax(pf, axis=1)
    pad_max = float(np.nanmax(ds["pad_force"].values))
    if "static_pad_force_along_track" in ds.data_vars:  # railbook >= 0.3: the train's statics
        centre = int(
            np.argmin(np.abs(ds["x_sleeper"].values - float(ds["x_pad"].values[ds.sizes["pad"] // 2])))
        )
        pad_static = float(ds["static_pad_force_along_track"].values[centre])
    else:
        pad_static = a["static_pad_force"]
    values = {
        "daf_contact": float(np.nanmax(f_wheel / f0)),
        "daf_pad": pad_max / pad_static,
        "daf_pad_single_wheel": pad_max / a["static_pad_force"],
        "daf_primary": float(np.nanmax(p_wheel / p0)),
        "max_contact_force": float(np.nanmax(f_wheel)),
        "min_contact_force": float(np.nanmin(cf)),
        "max_pad_force": pad_max,
        "max_primary_suspension_force": float(np.nanmax(p_wheel)),
        "contact_loss_time": float(np.nanmax(ds["contact_loss_time"].values)),
    }
    per_wheel = {"daf_contact_per_wheel": f_wheel / f0, "daf_primary_per_wheel": p_wheel / p0}
    along = {}
    if "static_pad_force_along_track" in ds.data_vars:
        for what in ("pad", "support"):
            along[f"daf_{what}_along_track"] = (
                ds[f"max_{what}_force_along_track"].values / ds[f"static_{what}_force_along_track"].values
            )
    return values, per_wheel, along
