"""One passage of a vehicle over a track: input checks, static start, time integration.

MODEL.md fixes the passage: the vehicle runs at constant speed from 40 m before to 40 m
after the model centre, starting in static equilibrium on a smooth rail; the irregularity
is ramped in with a half cosine over the first 5 m.
"""

from __future__ import annotations

import functools
import math
import time as _time

import numpy as np

from . import banded, contact as _contact, integration
from .irregularity import (SAMPLES_PER_WAVELENGTH, check_seed, get_psd,
                           irregularity as make_irregularity)
from .parameters import Track, Vehicle, load_track, load_vehicle
from .track import TrackModel, assemble
from .vehicle import check_model, static_state, vehicle_model

#: default time step [s] and rail elements per sleeper bay, from the convergence study
#: (benchmarks/convergence.py): halving either changes the maximum contact force for D2 at
#: 360 km/h by at most 0.06 % (dt) and 0.71 % (element length) on the three bundled tracks
DT = 5e-5
ELEMENTS_PER_BAY = 2
#: speed range the model is meant for [km/h]
SPEED_RANGE = (10.0, 500.0)
#: passage (MODEL.md) [m]
X_START, X_END, RAMP_LENGTH = -40.0, 40.0, 5.0
#: highest frequency the time step must resolve, whatever the profile [Hz]: the rail's
#: pinned-pinned and contact (P1) resonances lie below 1.5 kHz on every bundled track
F_TRACK_MAX = 1500.0
#: time steps per period of the highest frequency that matters (see check_time_step)
STEPS_PER_PERIOD = 10
#: number of monitored pads, centred on the model centre
N_PADS = 13
PROFILES = ("D1", "D2", "smooth")
#: largest sample spacing of an imported profile [m]: 8 samples per 2 m wavelength
MAX_PROFILE_SPACING = 0.25


@functools.lru_cache(maxsize=16)
def _track_model(track: Track, elements_per_bay: int) -> TrackModel:
    return assemble(track, elements_per_bay)


@functools.lru_cache(maxsize=16)
def _factor(track: Track, elements_per_bay: int, dt: float):
    tm = _track_model(track, elements_per_bay)
    c = integration.newmark_constants(dt)
    L = banded.cholesky(tm.K + c[1] * tm.C + c[0] * tm.M, tm.bandwidth)
    cols, lo = banded.element_columns(L, tm.elem_dofs)
    return L, cols, lo


@functools.lru_cache(maxsize=4)
def _static_factor(track: Track, elements_per_bay: int):
    tm = _track_model(track, elements_per_bay)
    return banded.cholesky(tm.K, tm.bandwidth)


@functools.lru_cache(maxsize=32)
def _random_profile(band, seed, psd):
    r = make_irregularity(band=band, seed=seed, psd=psd)
    return r["x"].values, r.values, float(r.attrs["wavelength_min"])


def check_speed(speed) -> float:
    lo, hi = SPEED_RANGE
    if isinstance(speed, bool) or not isinstance(speed, (int, float, np.integer, np.floating)) \
            or not math.isfinite(speed) or not (lo <= speed <= hi):
        raise ValueError(f"speed = {speed!r} km/h is not allowed; it must be a number in "
                         f"[{lo:g}, {hi:g}] km/h (the range the model is meant for)")
    return float(speed)


def highest_frequency(speed_ms: float, wavelength_min: float) -> float:
    """Highest frequency that matters [Hz]: the profile's shortest wavelength passed at the
    speed, or the track's resonances (F_TRACK_MAX), whichever is higher."""
    return max(speed_ms / wavelength_min, F_TRACK_MAX)


def check_time_step(dt, speed_ms: float, wavelength_min: float) -> float:
    """A time step resolving the highest frequency that matters with STEPS_PER_PERIOD."""
    f = highest_frequency(speed_ms, wavelength_min)
    dt_max = 1.0 / (STEPS_PER_PERIOD * f)
    if dt is None:
        return min(DT, dt_max)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (0 < dt <= dt_max):
        raise ValueError(f"dt = {dt!r} s is not allowed; it must be > 0 and at most "
                         f"{dt_max:.3g} s (1/{STEPS_PER_PERIOD} of the period of {f:.0f} Hz, the highest "
                         "frequency that matters at this speed and profile)")
    return float(dt)


def _profile_arrays(profile, seed, psd, x_lo, x_hi):
    """(x, r, shortest wavelength, label) of the profile to run on, checked."""
    import xarray as xr

    if isinstance(profile, str):
        if profile not in PROFILES:
            raise ValueError(f"profile = {profile!r} is not allowed; it must be one of "
                             f"{', '.join(PROFILES)} or an xarray.DataArray with dim 'x' [m]")
        if profile == "smooth":
            return None, None, math.inf, "smooth"
        check_seed(seed)
        x, r, lmin = _random_profile(profile, int(seed), get_psd(psd).name)
        return x, r, lmin, profile
    if not isinstance(profile, xr.DataArray) or profile.dims != ("x",):
        raise ValueError(f"profile = {type(profile).__name__} is not allowed; it must be one of "
                         f"{', '.join(PROFILES)} or a 1-D xarray.DataArray with dim 'x' [m]")
    x = np.asarray(profile["x"].values, float)
    r = np.asarray(profile.values, float)
    if len(x) < 4 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
        raise ValueError("profile: positions 'x' must be finite and strictly increasing (at least 4)")
    if not np.all(np.isfinite(r)):
        i = int(np.flatnonzero(~np.isfinite(r))[0])
        raise ValueError(f"profile: value at x = {x[i]:g} m is {r[i]!r}; a profile must not hold NaN")
    if x[0] > x_lo + 1e-9 or x[-1] < x_hi - 1e-9:
        raise ValueError(f"profile covers x = [{x[0]:g}, {x[-1]:g}] m; the run needs at least "
                         f"[{x_lo:g}, {x_hi:g}] m")
    spacing = float(np.max(np.diff(x)))
    if "wavelength_min" in profile.attrs:  # a synthetic profile knows its band
        lmin = float(profile.attrs["wavelength_min"])
        allowed = lmin / SAMPLES_PER_WAVELENGTH
        why = f"shortest wavelength {lmin:g} m / {SAMPLES_PER_WAVELENGTH}"
    else:  # a measured one carries wavelengths down to SAMPLES_PER_WAVELENGTH samples
        lmin = SAMPLES_PER_WAVELENGTH * spacing
        allowed = MAX_PROFILE_SPACING
        why = "a profile must resolve wavelengths of 2 m, the short end of the D1 band"
    if spacing > allowed * (1 + 1e-6):
        raise ValueError(f"profile: spacing {spacing:g} m is too coarse; at most {allowed:g} m ({why})")
    return x, r, lmin, str(profile.attrs.get("band", "user"))


def simulate(track="ballast", model="quarter_bogie", speed=360.0, profile="D1", seed=1,
             contact="linear", vehicle="hs17t", *, dt=None, elements_per_bay=None,
             psd="claus_schiehlen", x_start=X_START, x_end=X_END, element_correction=True):
    """Simulate one passage and return the labelled time histories.

    Parameters
    ----------
    track : str, Path or Track  bundled name, TOML path or Track
    model : {"half_axle", "quarter_bogie", "eighth_vehicle", "bogie"}
    speed : float  [km/h]
    profile : {"D1", "D2", "smooth"} or xarray.DataArray  irregularity [m] with dim "x" [m]
    seed : int  realisation of a random profile (same rail on every track and speed)
    contact : {"linear", "hertz"}
    vehicle : str, Path or Vehicle
    dt : float, optional  [s]  time step (default DT, or finer if the profile needs it)
    elements_per_bay : int, optional  rail elements per sleeper bay (default 4)
    psd : str  PSD of random profiles (see railbook.irregularity.PSDS)
    x_start, x_end : float  [m]  vehicle reference positions at start and end
    element_correction : bool  add the exact local flexibility of the loaded rail element
        (MODEL.md); False only to show what node interpolation alone does

    Returns
    -------
    xarray.Dataset  see API.md; time histories of contact, primary suspension, pad forces
    """
    from . import results

    t_wall = _time.perf_counter()
    trk = load_track(track)
    veh = load_vehicle(vehicle)
    check_model(model)
    law = _contact.check_law(contact)
    v_kmh = check_speed(speed)
    v = v_kmh / 3.6
    epb = ELEMENTS_PER_BAY if elements_per_bay is None else elements_per_bay
    vm = vehicle_model(model, veh)
    offsets = vm.wheel_offsets
    half = 0.5 * trk.length
    lo, hi = x_start + offsets.min(), x_end + offsets.max()
    if not (-half < lo < hi < half) or not (x_end > x_start):
        raise ValueError(f"x_start = {x_start!r} m, x_end = {x_end!r} m: the wheels would run over "
                         f"[{lo:g}, {hi:g}] m; they must stay within the model (-{half:g}, {half:g}) m")
    x_prof, r_prof, lmin, label = _profile_arrays(profile, seed, psd, lo, hi)
    dt = check_time_step(dt, v, lmin)

    tm = _track_model(trk, epb)
    n_steps = int(math.ceil((x_end - x_start) / v / dt - 1e-9))
    dt = (x_end - x_start) / v / n_steps
    t = np.arange(n_steps + 1) * dt
    s = v * t
    xw = x_start + s[None, :] + offsets[:, None]
    if r_prof is None:
        rw = np.zeros_like(xw)
    else:
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(x_prof, r_prof)
        ramp = np.where(s < RAMP_LENGTH, 0.5 * (1 - np.cos(np.pi * s / RAMP_LENGTH)), 1.0)
        rw = spline(xw) * ramp[None, :]
    F, P, pad, w, zw = run_arrays(tm, vm, veh, xw, rw, dt, law, element_correction)
    pads = monitored_pads(tm)
    return results.passage_dataset(
        time=t, x_wheel=xw, contact_force=F, primary_force=P, pad_force=pad,
        rail_deflection=w, wheel_displacement=zw, irregularity=rw, x_pad=tm.x_sleepers[pads],
        track=trk, vehicle=veh, model=model, speed=v_kmh, profile=label, seed=seed,
        contact=contact, dt=dt, elements_per_bay=epb, psd=get_psd(psd).name,
        static_contact_force=veh.static_wheel_load, static_primary_force=veh.static_primary_force,
        static_pad_force=static_pad_force(trk, veh, epb), wall_time=_time.perf_counter() - t_wall)


def run_arrays(tm: TrackModel, vm, veh: Vehicle, xw, rw, dt: float, law: int,
               element_correction: bool = True, return_state: bool = False):
    """Integrate from static equilibrium for given wheel positions and irregularities.

    Parameters
    ----------
    tm : TrackModel
    vm : VehicleModel
    veh : Vehicle
    xw : ndarray (n_wheels, n_steps + 1)  wheel positions at each step [m]
    rw : ndarray (n_wheels, n_steps + 1)  irregularity under each wheel [m]
    dt : float  [s]
    law : int  contact law (railbook.contact.LINEAR or HERTZ)
    element_correction : bool  include the local flexibility of the loaded element
    return_state : bool  also return the initial and final states (energy checks)

    Returns
    -------
    F, P, pad, w, zw : see railbook.integration.integrate; column 0 is the static state
    """
    trk = tm.track
    epb = tm.elements_per_bay
    elem, Nw = tm.interpolation(xw)
    alpha = tm.local_flexibility(xw) if element_correction else np.zeros(xw.shape)
    # static start: each wheel carries F0 on the rail
    F0 = veh.static_wheel_load
    Ls = _static_factor(trk, epb)
    load = np.zeros(tm.n_dof)
    for k in range(vm.n_wheels):
        np.add.at(load, tm.elem_dofs[elem[k, 0]], Nw[k, 0] * F0)
    u0 = np.empty(tm.n_dof)
    banded.chol_solve(Ls, load, u0, 0)
    w_rail0 = np.einsum("wk,wk->w", Nw[:, 0], u0[tm.elem_dofs[elem[:, 0]]]) + alpha[:, 0] * F0
    z_w0 = w_rail0 + rw[:, 0] + _contact.static_compression(F0, law, veh.hertz_stiffness,
                                                           veh.hertz_coefficient)
    z0 = static_state(vm, z_w0)
    pads = monitored_pads(tm)
    sr, ss = tm.pad_rail_dof[pads], tm.pad_support_dof[pads]
    centre = tm.rail_w_dof(0.0)
    L, cols, lo = _factor(trk, epb, dt)
    F, P, pad, w, zw, state = integration.integrate(
        L, cols, lo, tm.M, tm.C, u0, vm.M, vm.C, vm.K, vm.gravity_load, z0, vm.wheel_dofs,
        vm.bogie_dofs, tm.elem_dofs, elem, Nw, alpha, rw, law, veh.hertz_stiffness,
        veh.hertz_coefficient, veh.primary_stiffness, veh.primary_damping,
        veh.static_primary_force, dt, sr, ss, trk.pad_stiffness, trk.pad_damping, centre,
        return_state=True)
    F[:, 0] = F0
    P[:, 0] = veh.static_primary_force
    pad[:, 0] = trk.pad_stiffness * (u0[sr] - u0[ss])
    w[0] = u0[centre]
    zw[:, 0] = z0[vm.wheel_dofs]
    if return_state:
        return F, P, pad, w, zw, {"u0": u0, "z0": z0, **state}
    return F, P, pad, w, zw


def monitored_pads(tm: TrackModel) -> np.ndarray:
    """Indices of the N_PADS pads centred on the model centre."""
    c = int(np.argmin(np.abs(tm.x_sleepers)))
    h = N_PADS // 2
    return np.arange(c - h, c + h + 1)


def static_pad_force(track, vehicle="hs17t", elements_per_bay=ELEMENTS_PER_BAY) -> float:
    """Static force in the central pad with F0 standing right above it [N]."""
    trk, veh = load_track(track), load_vehicle(vehicle)
    tm = _track_model(trk, elements_per_bay)
    load = np.zeros(tm.n_dof)
    j = tm.rail_w_dof(0.0)
    load[j] = veh.static_wheel_load
    u = np.empty(tm.n_dof)
    banded.chol_solve(_static_factor(trk, elements_per_bay), load, u, 0)
    p = monitored_pads(tm)[N_PADS // 2]
    return float(trk.pad_stiffness * (u[tm.pad_rail_dof[p]] - u[tm.pad_support_dof[p]]))
