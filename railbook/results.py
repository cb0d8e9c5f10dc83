"""Labelled results: the xarray Dataset of a passage and its dynamic amplification factors.

numpy arrays come in, labels (dims, coords, units, long names, attrs) are added here only.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ._version import __version__
from .parameters import as_dict

#: DAF window: the wheel within this distance of the model centre [m] (MODEL.md)
DAF_WINDOW = 30.0


def _var(dims, data, units, long_name):
    return (dims, np.asarray(data), {"units": units, "long_name": long_name})


def _attr_safe(v):
    """netCDF-safe attribute value (no bool, no None)."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if v is None:
        return ""
    return v


def passage_dataset(*, time, x_wheel, contact_force, primary_force, pad_force, rail_deflection,
                    wheel_displacement, irregularity, x_pad, track, vehicle, model, speed,
                    profile, seed, contact, dt, elements_per_bay, psd, static_contact_force,
                    static_primary_force, static_pad_force, wall_time):
    """Build the Dataset of one passage (API.md) from the integrator's arrays."""
    nw = x_wheel.shape[0]
    dt_arr = np.diff(time, prepend=time[0])
    lost = (contact_force <= 0.0)
    loss_time = (lost * dt_arr[None, :]).sum(axis=1)
    ds = xr.Dataset(
        {
            "contact_force": _var(("wheel", "time"), contact_force, "N", "wheel-rail contact force"),
            "primary_suspension_force": _var(("wheel", "time"), primary_force, "N",
                                             "primary suspension force"),
            "pad_force": _var(("pad", "time"), pad_force, "N", "railpad force"),
            "rail_deflection": _var(("time",), rail_deflection, "m",
                                    "rail deflection at the model centre (positive down)"),
            "wheel_displacement": _var(("wheel", "time"), wheel_displacement, "m",
                                       "wheel displacement (positive down)"),
            "irregularity_at_wheel": _var(("wheel", "time"), irregularity, "m",
                                          "irregularity under the wheel, ramped in (positive = dip)"),
            "contact_loss_time": _var(("wheel",), loss_time, "s", "time without wheel-rail contact"),
        },
        coords={
            "time": ("time", time, {"units": "s", "long_name": "time"}),
            "wheel": ("wheel", np.arange(1, nw + 1), {"units": "1", "long_name": "wheel (1 = leading)"}),
            "pad": ("pad", np.arange(-(len(x_pad) // 2), len(x_pad) - len(x_pad) // 2),
                    {"units": "1", "long_name": "pad number from the model centre"}),
            "x_wheel": (("wheel", "time"), x_wheel, {"units": "m", "long_name": "wheel position from the model centre"}),
            "x_pad": ("pad", x_pad, {"units": "m", "long_name": "pad position from the model centre"}),
        },
    )
    attrs = {
        "track": track.name, "model": model, "vehicle": vehicle.name, "speed": float(speed),
        "speed_units": "km/h", "profile": str(profile), "seed": int(seed), "contact": contact,
        "psd": psd, "static_contact_force": float(static_contact_force),
        "static_primary_suspension_force": float(static_primary_force),
        "static_pad_force": float(static_pad_force), "time_step": float(dt),
        "elements_per_bay": int(elements_per_bay), "contact_lost": int(lost[:, 1:].any()),
        "railbook_version": __version__, "wall_time": float(wall_time),
    }
    attrs.update({f"track.{k}": _attr_safe(v) for k, v in as_dict(track).items()})
    attrs.update({f"vehicle.{k}": _attr_safe(v) for k, v in as_dict(vehicle).items()})
    ds.attrs.update(attrs)
    return ds


def daf(ds: xr.Dataset, window: float = DAF_WINDOW) -> xr.Dataset:
    """Dynamic amplification factors of a passage (MODEL.md).

    DAF_contact = max contact force / F0 and DAF_primary = max primary force / (m_b + m_c) g,
    both while the wheel is within +-window of the centre; DAF_pad = max over the passage
    and the monitored pads / the static central pad force with F0 right above it.

    Parameters
    ----------
    ds : xarray.Dataset  from :func:`railbook.simulate`
    window : float  [m]

    Returns
    -------
    xarray.Dataset  daf_contact, daf_pad, daf_primary [-], and the extremes they come from
    """
    inside = np.abs(ds["x_wheel"]) <= window
    cf = ds["contact_force"].where(inside)
    pf = ds["primary_suspension_force"].where(inside)
    out = xr.Dataset({
        "daf_contact": _var((), float(cf.max()) / ds.attrs["static_contact_force"], "1",
                            "dynamic amplification factor of the contact force"),
        "daf_pad": _var((), float(ds["pad_force"].max()) / ds.attrs["static_pad_force"], "1",
                        "dynamic amplification factor of the railpad force"),
        "daf_primary": _var((), float(pf.max()) / ds.attrs["static_primary_suspension_force"], "1",
                            "dynamic amplification factor of the primary suspension force"),
        "max_contact_force": _var((), float(cf.max()), "N", "maximum contact force"),
        "min_contact_force": _var((), float(cf.min()), "N", "minimum contact force"),
        "max_pad_force": _var((), float(ds["pad_force"].max()), "N", "maximum railpad force"),
        "max_primary_suspension_force": _var((), float(pf.max()), "N",
                                             "maximum primary suspension force"),
        "contact_loss_time": _var((), float(ds["contact_loss_time"].max()), "s",
                                  "longest time without contact (any wheel)"),
    })
    out.attrs = {k: ds.attrs[k] for k in ("track", "model", "speed", "profile", "seed", "contact")}
    return out
