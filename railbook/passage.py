"""One passage of a vehicle over a track: static start, time integration, labelled result.

:func:`simulate` checks its arguments and builds a :class:`railbook.case.Case`
(:func:`railbook.case.make_case`), :func:`run` computes it. The passage (docs/model.md):
constant speed from ``x_start`` to ``x_end``, static equilibrium on a smooth rail at the
start, the irregularity ramped in with a half cosine over the first RAMP_LENGTH.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time as _time

import numpy as np

from . import banded, integration
from . import contact as _contact
from . import options as _options
from .base import checks
from .base.defaults import ELEMENTS_PER_BAY, N_PADS, RAMP_LENGTH
from .case import Case, make_case
from .irregularity import DEFAULT_LENGTH, PERIOD, default_spacing, half_samples
from .irregularity import irregularity as make_irregularity
from .line import Line
from .parameter_files import load_track, load_vehicle
from .parameters import Track
from .statics import static_envelopes
from .track import TrackModel, check_elements_per_bay, track_model

#: largest spacing of the rail samples the rolling wheel is put on [m]: the polyline's error,
#: h^2 max|r''| / 8, is below 0.2 um for the paper's D2 at 1 mm (tests/test_contact_input.py
#: shows the impact of a flat converged)
TRAJECTORY_SPACING = 1e-3


def _random_profile(band, seed, psd, length=None):
    """(x, r) [m]: the realisation (band, seed, psd) over ``length`` [m] (None:
    DEFAULT_LENGTH), sampled as railbook.irregularity samples it.

    They are the middle samples of the same realisation over a longer span (twice
    DEFAULT_LENGTH times a power of 2, at most PERIOD / 2), kept for reuse (:func:`_random_span`): a
    realisation is one function of x, sampled at x = k h whatever its length, so the samples
    of ``length`` alone are bit for bit these. The passages of one realisation at several
    speeds, whose run-ins make them several lengths, compute its FFT once.
    """
    L = DEFAULT_LENGTH if length is None else length
    if checks.is_number(L) and 0 < L <= PERIOD / 2:  # else irregularity's own refusal, below
        L = float(L)
        doublings = max(0, math.ceil(math.log2(L / (2 * DEFAULT_LENGTH)) - 1e-12))
        try:
            x, r = _random_span(band, seed, psd, min(2 * DEFAULT_LENGTH * 2**doublings, PERIOD / 2))
        except ValueError:  # the span refused (its amplitude beyond the length): the length alone
            pass
        else:
            n, m = (len(x) - 1) // 2, half_samples(L, default_spacing(band))
            return x[n - m : n + m + 1], r[n - m : n + m + 1]
    p = make_irregularity(band=band, seed=seed, psd=psd, length=length)
    return p["x"].values, p.values


@functools.lru_cache(maxsize=32)
def _random_span(band, seed, psd, span):
    """(x, r) [m] of a realisation over ``span`` [m] (railbook.irregularity), the last 32 kept
    (read-only: every passage of the realisation shares them)."""
    r = make_irregularity(band=band, seed=seed, psd=psd, length=span)
    x, r = r["x"].values, r.values
    x.setflags(write=False)
    r.setflags(write=False)
    return x, r


@_options.passage_signature
def simulate(**opts):
    """Simulate one passage and return the labelled time histories.

    Every option is checked before anything is computed (:func:`railbook.make_case`).

    Parameters
    ----------
    {options}

    Returns
    -------
    xarray.Dataset
        time histories of contact, primary suspension and pad forces (docs/api.md),
        labelled by scalar coordinates track, profile, speed, realization, vehicle, model,
        contact, cars
    """
    t_wall = _time.perf_counter()
    return run(make_case(**opts), t_wall)


def run(case: Case, t_wall: float | None = None):
    """Compute the passage of a :class:`railbook.case.Case`; returns its Dataset.

    Parameters
    ----------
    case : Case
    t_wall : float, optional
        perf_counter() at the start of the call, for the wall_time attr
    """
    return run_lanes([case], t_wall)[0]


def lane_key(case: Case) -> tuple:
    """Cases with equal keys run together as lanes of one loop (only their rails differ)."""
    return dataclasses.replace(case, seed=0, profile_samples=None, profile="", psd="").key()


def run_lanes(cases, t_wall: float | None = None) -> list:
    """The passages of several cases that differ only in their rail (realisations: seed or
    sampled profile), integrated together in one loop, one lane each; their Datasets.

    Each lane's arithmetic is the one of its passage alone, so the results are identical to
    running the cases one by one. More than railbook.banded.LANE_WIDTH cases run in loops of
    at most that many.

    Parameters
    ----------
    cases : sequence of Case
        equal but for seed, profile, psd and profile samples (railbook.passage.lane_key)
    t_wall : float, optional
        perf_counter() at the start, for the wall_time attr
    """
    from . import results

    t_wall = _time.perf_counter() if t_wall is None else t_wall
    cases = list(cases)
    if len(cases) > 1 and len({lane_key(c) for c in cases}) != 1:
        raise ValueError("cases = [...] is not allowed; lanes must differ only in their rail (seed, profile)")
    if len(cases) > banded.LANE_WIDTH:  # the loop integrates at most LANE_WIDTH lanes at once
        w = banded.LANE_WIDTH
        return [ds for j in range(0, len(cases), w) for ds in run_lanes(cases[j : j + w], t_wall)]
    case = cases[0]
    vm = case.vehicle_model()
    t, xw = wheel_positions(case, vm.wheel_offsets)
    if case.contact_input == "trajectory":
        rw = np.stack([rolling_irregularity(c, vm, xw, t) for c in cases], axis=2)
    else:
        wr = wheel_irregularity(case, vm, xw, t)
        rw = np.stack([rail_irregularity(c, xw, t) + wr for c in cases], axis=2)
    law = _contact.check_law(case.contact)
    if case.window is None:
        tm = track_model(case.track, case.elements_per_bay)
        out = run_arrays(tm, vm, xw, rw, case.dt, law, case.element_correction, envelope_from=case.n_run_in)
        x_sleepers = tm.x_sleepers
    else:
        from . import window
        from .layout import layout

        out = window.run(case, vm, xw, rw, law, case.window)
        x_sleepers = layout(case.track, case.elements_per_bay).x_sleepers
    heaviest = vm.vehicles[int(np.argmax(vm.static_wheel_loads))]
    statics = (
        static_pad_force(case.track, heaviest, case.elements_per_bay),
        *static_envelopes(case.track, vm, case.elements_per_bay),
    )
    wall = (_time.perf_counter() - t_wall) / len(cases)
    k = case.n_run_in  # results from x_start on: the run-in is dropped, time 0 at x_start
    if k:  # supports no wheel came within reach of after the run-in: nothing recorded
        reach = integration.ENVELOPE_REACH
        seen = (x_sleepers >= xw[:, k:].min() - reach) & (x_sleepers <= xw[:, k:].max() + reach)
        for env in (out.pad_force_envelope, out.support_force_envelope, out.rail_deflection_envelope):
            env[:, ~seen] = np.nan
    keep = slice(None)
    if case.report_length is not None:  # the supports of the route without the run-in's track
        inside = np.flatnonzero(np.abs(x_sleepers) <= 0.5 * case.report_length + 1e-9)
        keep = slice(int(inside[0]), int(inside[-1]) + 1)
        out = out._replace(
            pad_force_envelope=out.pad_force_envelope[:, keep],
            support_force_envelope=out.support_force_envelope[:, keep],
            rail_deflection_envelope=out.rail_deflection_envelope[:, keep],
        )
        statics = (statics[0], statics[1][keep], statics[2][keep])
        x_sleepers = x_sleepers[keep]
    return [
        results.passage_dataset(
            c,
            vm,
            t[k:] - t[k],
            xw[:, k:],
            rw[:, k:, lane],
            _evaluated(_lane(out, lane), k),
            x_sleepers,
            monitored_pads(case.track, x_sleepers),
            statics,
            wall,
        )
        for lane, c in enumerate(cases)
    ]


def _lane(out, lane: int):
    """One lane of railbook.integration.Outputs (arrays without the lane dimension)."""
    return type(out)(*(a[lane] for a in out))


def _evaluated(out, k: int):
    """The outputs from step k on (the time histories; the envelopes are kept from then on
    already)."""
    if k == 0:
        return out
    return out._replace(
        contact_force=out.contact_force[:, k:],
        primary_force=out.primary_force[:, k:],
        pad_force=out.pad_force[:, k:],
        rail_deflection=out.rail_deflection[k:],
        wheel_displacement=out.wheel_displacement[:, k:],
    )


def wheel_positions(case: Case, offsets):
    """Times [s] from the start of the run and wheel positions (wheel, time) [m] of a
    passage, its run-in included (the reference point at x_start - run_in at time 0)."""
    t = np.arange(case.n_run_in + case.n_steps + 1) * case.dt
    x0 = case.x_start - case.n_run_in * case.dt * case.speed_ms if case.n_run_in else case.x_start
    xw = x0 + case.speed_ms * t[None, :] + np.asarray(offsets)[:, None]
    return t, xw


def _ramp(case: Case, t):
    """The half-cosine ramp of the irregularity over the first RAMP_LENGTH of the passage."""
    s = case.speed_ms * t
    return np.where(s < RAMP_LENGTH, 0.5 * (1 - np.cos(np.pi * s / RAMP_LENGTH)), 1.0)


def rail_irregularity(case: Case, xw, t):
    """Rail irregularity under each wheel (wheel, time) [m], ramped in over RAMP_LENGTH (a
    random profile: the default 120 m, or longer for a train or a run-in, the same
    realisation, only longer)."""
    rail = _rail_samples(case, xw)
    if rail is None:
        return np.zeros_like(xw)
    from .spline import cubic_spline

    return cubic_spline(*rail)(xw) * _ramp(case, t)[None, :]


def _rail_samples(case: Case, xw):
    """(x, r) [m] of the rail the wheels run on, before any interpolation (None: smooth)."""
    if case.profile == "smooth" and case.profile_samples is None:
        return None
    if case.profile_samples is not None:
        return case.profile_samples.x, case.profile_samples.r
    reach = float(np.max(np.abs(xw)))
    length = None if reach < 0.5 * DEFAULT_LENGTH - 1.0 else 2.0 * math.ceil(reach + 2.0)
    return _random_profile(case.profile, case.seed, case.psd, length)


def rolling_irregularity(case: Case, vm, xw, t):
    """The trajectory contact input (wheel, time) [m]: the path of the centre of each rigid
    wheel rolling over the rail and its flats (railbook.trajectory), ramped in.

    The rail is the cubic spline of its samples, sampled every TRAJECTORY_SPACING (or at its
    own samples where they are closer) over the wheels' travel, as the polyline
    railbook.trajectory takes.
    """
    from . import trajectory
    from .spline import cubic_spline

    rail = _rail_samples(case, xw)
    out = np.zeros_like(xw)
    for i in range(xw.shape[0]):
        radius = float(vm.vehicles[i].wheel_radius) if vm.vehicles[i].wheel_radius else None
        flats = [d for d in case.wheel_defects if d.wheel == i]
        if radius is None:
            vm.vehicles[i].require("wheel_radius", 'contact_input = "trajectory"')
        w = trajectory.MAX_SEARCH_FRACTION * radius
        lo, hi = float(xw[i].min()) - w - 0.01, float(xw[i].max()) + w + 0.01
        if rail is None:
            rx, rr = np.array([lo, hi]), np.zeros(2)
        else:
            x_prof, r_prof = rail
            h = min(TRAJECTORY_SPACING, float(np.min(np.diff(x_prof))))
            rx = np.linspace(lo, hi, int(math.ceil((hi - lo) / h)) + 1)
            # beyond a sampled profile's ends (at most the search window), its end values
            rr = cubic_spline(x_prof, r_prof)(np.clip(rx, x_prof[0], x_prof[-1]))
        search = _search(rx, rr, radius, flats)
        out[i] = trajectory.rolling_contact_input(xw[i], rx, rr, radius, flats, search=search)
    return out * _ramp(case, t)[None, :]


def _search(rail_x, rail_r, radius, flats):
    """The search window of railbook.trajectory [m] from the rail's local height range.

    A contact at an offset u from the wheel's centre needs the rail to lie u^2 / 2R - (the
    flats' largest reduction) below the rail under the centre (railbook.trajectory); within
    W0 = MAX_SEARCH_FRACTION R of the centre it lies at most the local range dz of the rail
    over a width 2 W0 lower, so W = SEARCH_MARGIN sqrt(2 R (dz + reduction)) holds every
    contact (W0 at most, where 0.134 R, 62 mm on a 0.46 m wheel, exceeds any profile railbook
    takes); at least 10 mm.
    """
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    from . import trajectory

    w0 = trajectory.MAX_SEARCH_FRACTION * radius
    if np.ptp(rail_r) == 0.0:
        dz = 0.0
    else:
        size = 2 * int(math.ceil(w0 / float(np.min(np.diff(rail_x))))) + 1
        dz = float(np.max(maximum_filter1d(rail_r, size) - minimum_filter1d(rail_r, size)))
    reduction = trajectory.search_window(np.zeros(1), radius, flats) ** 2 / (
        2.0 * radius * trajectory.SEARCH_MARGIN**2
    )
    w = trajectory.SEARCH_MARGIN * math.sqrt(2.0 * radius * (dz + reduction))
    return min(max(w, 0.01), w0)


def wheel_irregularity(case: Case, vm, xw, t):
    """Wheel-side irregularity (wheel flats) under each wheel (wheel, time) [m], ramped in."""
    r = np.zeros_like(xw)
    for d in case.wheel_defects:  # several flats on one wheel: the deepest at each point
        np.maximum(r[d.wheel], d.profile(xw[d.wheel], vm.vehicles[d.wheel].wheel_radius), out=r[d.wheel])
    return r * _ramp(case, t)[None, :] if case.wheel_defects else r


def run_arrays(
    tm: TrackModel,
    vm,
    xw,
    rw,
    dt: float,
    law: int,
    element_correction: bool = True,
    return_state: bool = False,
    envelope_from: int = 0,
):
    """Integrate from static equilibrium for given wheel positions and irregularities.

    Parameters
    ----------
    tm : TrackModel
    vm : VehicleModel
    xw : ndarray (n_wheels, n_steps + 1)
        [m] wheel positions at each step
    rw : ndarray (n_wheels, n_steps + 1[, lanes])
        [m] irregularity under each wheel (per lane: several rails at once)
    dt : float
        [s]
    law : int
        contact law (railbook.contact.LINEAR or HERTZ)
    element_correction : bool
        include the local flexibility of the loaded element
    return_state : bool
        also return the final railbook.integration.State (energy checks)
    envelope_from : int
        the envelopes along the track are kept from this step on (the end of a run-in)

    Returns
    -------
    railbook.integration.Outputs (and the State); column 0 is the static state. Given ``rw``
    without lanes, the arrays have none (and the State's arrays neither); with lanes, every
    array's first dimension is the lane.
    """
    single = np.ndim(rw) == 2
    alpha = tm.local_flexibility(xw) if element_correction else np.zeros(xw.shape)
    exc = integration.excitation(*tm.interpolation(xw), alpha, rw, xw, tm.x_sleepers, envelope_from)
    lanes = exc.r.shape[2]
    u0, z0, F0, P0 = integration.static_start(
        tm, vm, exc.elem[:, 0], exc.Nw[:, 0], exc.alpha[:, 0], exc.r[:, 0], law
    )
    pads = monitored_pads(tm.track, tm.x_sleepers)
    ts = integration.track_system(tm, dt, all_velocities=return_state)
    vs = integration.vehicle_system(vm, dt)
    con = integration.contact_law(law, vm)
    st = integration.initial_state(u0, z0, F0, P0, lanes, len(ts.vdof))
    nw, ns1 = xw.shape
    wk = integration.work_arrays(tm.n_dof, z0.shape[0], nw, len(P0), lanes, len(ts.pad_rail))
    out = integration.outputs(lanes, nw, ns1, len(pads), len(tm.x_sleepers))
    centre = (
        tm.rail_w_dof(0.0) if isinstance(tm.track, Track) else _nearest_rail_dof(tm, 0.5 * tm.track.length)
    )
    chunk = integration.Chunk(0, ns1 - 1, 0, 0, np.asarray(pads, np.int64), int(centre))
    st = integration.run_chunk(ts, vs, con, exc, st, wk, out, chunk, dt)
    # column 0: the static start
    pad0 = tm.pad_stiffness * (u0[tm.pad_rail_dof] - u0[tm.pad_support_dof])
    top, bot = tm.support_top, tm.support_bottom
    sup0 = tm.support_stiffness * (u0[top] - np.where(bot >= 0, u0[np.maximum(bot, 0)], 0.0))
    sup0[tm.gaps > 0] = P0
    out.contact_force[:, :, 0] = F0
    out.primary_force[:, :, 0] = vm.static_primary_forces
    out.pad_force[:, :, 0] = pad0[pads]
    out.rail_deflection[:, 0] = u0[centre]
    out.wheel_displacement[:, :, 0] = z0[vm.wheel_dofs].T
    for env, static in (
        (out.pad_force_envelope, pad0),
        (out.support_force_envelope, sup0),
        (out.rail_deflection_envelope, u0[tm.pad_rail_dof]),
    ):
        np.maximum(env, static[None, :], out=env)
    if single:
        out = type(out)(*(a[0] for a in out))
    if not return_state:
        return out
    P = integration.banded.PAD
    n = tm.n_dof
    st = st._replace(u=st.u[P : P + n], u_prev=st.u_prev[P : P + n], v=st.v[:n])
    if single:
        st = type(st)(*(a[..., 0] for a in st))
    return out, st


def _nearest_rail_dof(tm: TrackModel, x: float) -> int:
    return int(tm.node_w_dof[int(np.argmin(np.abs(tm.x_nodes - x)))])


def monitored_pads(track, x_sleepers) -> np.ndarray:
    """Indices of the N_PADS pads centred on the model centre (a line's middle)."""
    centre = 0.0 if isinstance(track, Track) else 0.5 * track.length
    c = int(np.argmin(np.abs(x_sleepers - centre)))
    h = N_PADS // 2
    return np.arange(c - h, c + h + 1)


def static_pad_force(track, vehicle="hs17t", elements_per_bay=None) -> float:
    """Static force in the central pad with F0 standing right above it [N] (the paper's
    single-wheel reference of DAF_pad; a line: of the uniform track of the segment at its
    middle).

    Parameters
    ----------
    track : str, Path, Track or Line
    vehicle : str, Path or Vehicle
    elements_per_bay : int, optional
    """
    epb = ELEMENTS_PER_BAY if elements_per_bay is None else check_elements_per_bay(elements_per_bay)
    trk, veh = load_track(track), load_vehicle(vehicle)
    if isinstance(trk, Line):
        trk = trk.segments[int(trk.segment_at(0.5 * trk.length))].track
    tm = track_model(trk, epb)
    load = np.zeros(tm.n_dof)
    j = tm.rail_w_dof(0.0)
    load[j] = veh.static_wheel_load
    u = tm.static_solve(load)
    p = monitored_pads(tm.track, tm.x_sleepers)[N_PADS // 2]
    return float(trk.pad_stiffness * (u[tm.pad_rail_dof[p]] - u[tm.pad_support_dof[p]]))
