"""The moving window: a model that holds only the track around the train.

A passage along a route of length R on a model of the whole route costs (steps x DOFs) ~ R^2.
With ``window`` (railbook.simulate's option), the model holds the rail and supports from
WINDOW_MARGIN + ABSORBING_LENGTH before the rearmost wheel to as far beyond the leading one
(plus a stride WINDOW_STRIDE), so that the cost per metre of route no longer depends on the
route's length:

- the route's layout (railbook.layout) is made once; a window is a slice of it, nodes
  ``i0 .. i1``, assembled on its own (railbook.track.assemble_layout). Its DOFs are the route's
  ``d0 .. d1`` in the same order, so moving the window moves the state by an offset;
- the window moves in steps: it holds still while the train runs a stride, then jumps ahead by
  whole supports; the state is carried over (the track entering at the front is at rest: the
  train's static basin has decayed there by exp(-beta WINDOW_MARGIN) < 1e-9);
- at an end that is not the route's, the rail runs into an absorbing zone of ABSORBING_LENGTH:
  viscous dampers to ground at the rail nodes, growing as the square of the depth into the zone
  to ABSORBING_DAMPING per metre of rail, so that the waves the train radiates are not
  reflected back (the static basin is not affected by dampers). At the route's own ends the
  window is the route: free rail ends, as the whole-route model has them;
- windows of equal content (a uniform track: all but those at the route's ends) are the same
  model: assembled and factorised once (by content, railbook.layout.Layout.content_key); a
  line's junction, a varying support or a void makes the windows that hold it differ. A void's
  depth is not part of that content (only that the support has one: its spring is out of the
  matrices), so the same windows with deeper or shallower voids (railbook.settle's steps)
  share their factorisations, each with its own gaps;
- the envelopes along the track are recorded as the supports pass through the windows
  (railbook.integration.Chunk's offsets), the monitored pads' and the centre's histories while
  they are in a window (zero before: the track at rest).

tests/test_window.py checks the window against the whole-route model (maximum contact, pad and
support forces within 0.2 % on Table 7 cases, a transition and a hanging sleeper) and that the
time per metre does not depend on the route's length (benchmarks/window.py measures it).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from . import banded, beam, integration
from .base.defaults import N_PADS

#: the track held beyond the outermost wheels, before the absorbing zone [m]
WINDOW_MARGIN = 20.0
#: the absorbing zone at a window's end [m] and the damping reached at its far end, per metre
#: of rail [N s/m^2]
ABSORBING_LENGTH, ABSORBING_DAMPING = 12.0, 2.0e5
#: how far the train runs before the window moves [m]
WINDOW_STRIDE = 5.0
#: ``window="auto"`` runs the whole route at once when a window would hold at least this
#: fraction of it (nothing to gain); a margin given as a number always makes a window
AUTO_WHOLE_ROUTE = 0.7


class _Content:
    """A window's layout, compared and hashed by its content (for the model cache): which
    supports have voids, not how deep they are (:func:`window_model` gives each its own)."""

    def __init__(self, lay, absorb_left: bool, absorb_right: bool, elements_per_bay: int, track):
        self.lay, self.track, self.epb = lay, track, elements_per_bay
        self.absorb = (absorb_left, absorb_right)
        self.key = (lay.content_key(), absorb_left, absorb_right, elements_per_bay)

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return isinstance(other, _Content) and self.key == other.key


def window_model(content: _Content):
    """The assembled model of a window (absorbing zones added) with its own voids' gaps: the
    model kept for its content, sharing its matrices and factorisations (TrackModel's kept
    factors), its gaps replaced where they differ."""
    tm = _window_model(content)
    gaps = content.lay.gaps
    if np.array_equal(tm.gaps, gaps):
        return tm
    return dataclasses.replace(tm, gaps=np.array(gaps, float))  # the same _kept: shared factors


@functools.lru_cache(maxsize=128)
def _window_model(content: _Content):
    from .track import assemble_layout

    tm = assemble_layout(content.lay, content.track, content.epb)
    x = content.lay.x
    damping = np.zeros(len(x))
    for side, on in zip(("left", "right"), content.absorb):
        if on:
            depth = (x[0] + ABSORBING_LENGTH - x) if side == "left" else (x - (x[-1] - ABSORBING_LENGTH))
            xi = np.clip(depth / ABSORBING_LENGTH, 0.0, 1.0)
            damping += ABSORBING_DAMPING * xi**2
    if damping.any():  # the rail (and slab) length each node stands for: half its two elements
        le = np.diff(x)
        tributary = 0.5 * (np.concatenate([[0.0], le]) + np.concatenate([le, [0.0]]))
        import scipy.sparse as sp

        c = damping * tributary
        dofs, vals = [tm.node_w_dof], [c]
        slab = content.lay.in_slab()
        if slab.any():  # the slab's deflection DOF follows the rail's two DOFs (w, theta)
            dofs.append(tm.node_w_dof[slab] + 2)
            vals.append(c[slab])
        d = np.concatenate(dofs)
        C = tm.C + sp.csr_matrix((np.concatenate(vals), (d, d)), shape=tm.C.shape)
        C.eliminate_zeros()
        object.__setattr__(tm, "C", C)
    return tm


def window_length(span: float, margin: float) -> float:
    """[m] the length of track a window holds for wheels spanning ``span`` [m]."""
    return span + 2.0 * (margin + ABSORBING_LENGTH) + WINDOW_STRIDE + 2.0


def margin_of(window) -> float:
    """The margin [m] of a window option (None: no window)."""
    if window is None:
        return None
    return WINDOW_MARGIN if window == "auto" else float(window)


def plan(x_supports, x_rear, x_front, margin: float) -> list:
    """The windows of a passage: (first step, last step, first support, last support) each.

    Parameters
    ----------
    x_supports : ndarray  [m]  the route's supports
    x_rear, x_front : ndarray (steps + 1,)  [m]  the rearmost and the leading wheel at each step
    margin : float  [m]  track held beyond the outermost wheels before the absorbing zone
    """
    reach = margin + ABSORBING_LENGTH
    n = len(x_supports)
    out = []
    s0, last = 0, len(x_rear) - 1
    while True:
        k0 = max(int(np.searchsorted(x_supports, x_rear[s0] - reach, side="right")) - 1, 0)
        k1 = min(int(np.searchsorted(x_supports, x_front[s0] + reach + WINDOW_STRIDE, side="left")), n - 1)
        # the window holds while the leading wheel keeps its reach from the window's front
        # (for ever at the route's end) and the rear its reach from the back
        if k1 == n - 1:
            s1 = last
        else:
            beyond = np.flatnonzero(x_front[s0:] + reach > x_supports[k1])
            s1 = last if not len(beyond) else max(s0 + int(beyond[0]) - 1, s0 + 1)
        out.append((s0, min(s1, last), k0, k1))
        if s1 >= last:
            return out
        s0 = s1


def run(case, vm, xw, rw, law: int, margin: float):
    """A passage on moving windows: the Outputs of railbook.passage.run_arrays (lanes first).

    Parameters
    ----------
    case : railbook.case.Case
    vm : railbook.vehicle.VehicleModel
    xw : ndarray (wheel, step)  [m]  wheel positions on the route
    rw : ndarray (wheel, step, lane)  [m]  irregularity under each wheel
    law : int  contact law
    margin : float  [m]  the window's margin (WINDOW_MARGIN for "auto")
    """
    from .layout import layout
    from .line import Line

    lay = layout(case.track, case.elements_per_bay)
    x = lay.x
    starts = lay.dof_starts()
    le = np.diff(x)
    rail = lay.rail
    timoshenko = rail.theory == "timoshenko"
    phi = (
        beam.shear_parameter(
            rail.youngs_modulus, rail.second_moment, rail.shear_coefficient, rail.shear_modulus, rail.area, le
        )
        if timoshenko
        else np.zeros(len(le))
    )
    # the excitation on the route's elements (a window's are a slice)
    e = np.clip(np.searchsorted(x[:-1], xw, side="right") - 1, 0, len(le) - 1)
    a = xw - x[e]
    Nw, _ = beam.shape_functions(a / le[e], le[e], phi[e])
    alpha = (
        beam.local_flexibility(
            a,
            le[e],
            rail.youngs_modulus,
            rail.second_moment,
            rail.shear_coefficient,
            rail.shear_modulus,
            rail.area,
            shear=timoshenko,
        )  # fmt: skip
        if case.element_correction
        else np.zeros(xw.shape)
    )
    xs = lay.x_sleepers
    exc = integration.excitation(e, Nw, alpha, rw, xw, xs, case.n_run_in)
    lanes = exc.r.shape[2]
    nw, ns1 = xw.shape
    centre_x = 0.0 if not isinstance(case.track, Line) else 0.5 * case.track.length
    c = int(np.argmin(np.abs(xs - centre_x)))
    pads = np.arange(c - N_PADS // 2, c + N_PADS // 2 + 1)
    centre_node = int(np.argmin(np.abs(x - centre_x)))
    centre_dof = int(starts[centre_node])
    out = integration.outputs(lanes, nw, ns1, len(pads), len(xs))
    vs = integration.vehicle_system(vm, case.dt)
    con = integration.contact_law(law, vm)
    windows = plan(xs, xw.min(axis=0), xw.max(axis=0), margin)
    kinds = _support_kinds(lay)
    models = {}  # the windows of this passage by content: (model, its TrackSystem)
    st = prev = wk = None
    for s0, s1, k0, k1 in windows:
        i0 = 0 if k0 == 0 else int(lay.sleeper_node[k0])
        i1 = len(x) - 1 if k1 == len(xs) - 1 else int(lay.sleeper_node[k1])
        key = (kinds[k0 : k1 + 1].tobytes(), i0 == 0, i1 == len(x) - 1, i1 - i0)
        if key not in models:
            sub = lay.slice(i0, i1)
            tm = window_model(_Content(sub, i0 > 0, i1 < len(x) - 1, case.elements_per_bay, case.track))
            models[key] = (tm, integration.track_system(tm, case.dt))
        tm, ts = models[key]
        d0 = int(starts[i0])
        if st is None:  # the static start, on the first window
            loc = exc.elem[:, 0] - i0
            u0, z0, F0, P0 = integration.static_start(
                tm, vm, loc, exc.Nw[:, 0], exc.alpha[:, 0], exc.r[:, 0], law
            )
            st = integration.initial_state(u0, z0, F0, P0, lanes, len(ts.vdof))
            _record_start(out, tm, u0, F0, P0, z0, vm, pads - k0, centre_dof - d0, k0)
        else:
            st = _carry(st, prev, ts, tm.n_dof, d0, k0, lanes)
        if (
            wk is None
            or wk.r.shape[0] != tm.n_dof
            or wk.cm.shape[0] != nw + len(ts.void)
            or wk.env.shape[1] != len(ts.pad_rail)
        ):
            wk = integration.work_arrays(tm.n_dof, st.z.shape[0], nw, len(ts.void), lanes, len(ts.pad_rail))
        else:  # the wheels' influence windows start empty
            wk.Y[:] = 0.0
            wk.ylo[:] = 0
        mon = np.where((pads >= k0) & (pads <= k1), pads - k0, -1).astype(np.int64)
        centre = centre_dof - d0 if d0 <= centre_dof < d0 + tm.n_dof else -1
        chunk = integration.Chunk(s0, s1, i0, k0, mon, int(centre))
        st = integration.run_chunk(ts, vs, con, exc, st, wk, out, chunk, case.dt)
        prev = (ts, d0, k0)
    return out


def _support_kinds(lay) -> np.ndarray:
    """An integer per support: equal for supports whose everything is equal (topology, values,
    void, and the nodes up to the next support, relative), so that a window's content is the
    sequence of its supports' kinds."""
    nodes = lay.sleeper_node
    x = lay.x
    nxt = np.concatenate([nodes[1:], [len(x) - 1]])
    bay = np.round((x[nxt] - x[nodes]) * 1e9)
    count = nxt - nodes
    slab = lay.in_slab()[nodes]
    hinge = np.array([any(a <= i < b for i in lay.hinges) for a, b in zip(nodes, nxt)])
    topo = np.unique(lay.topology, return_inverse=True)[1]
    cols = [topo, bay, count, slab, hinge, lay.gaps] + [lay.values[k] for k in sorted(lay.values)]
    rows = np.stack([np.asarray(c, float) for c in cols], axis=1)
    return np.unique(rows, axis=0, return_inverse=True)[1].astype(np.int64).ravel()


def _record_start(out, tm, u0, F0, P0, z0, vm, mon, centre, k0):
    """Column 0 (the static start) of the outputs, and the envelopes' starting values."""
    pad0 = tm.pad_stiffness * (u0[tm.pad_rail_dof] - u0[tm.pad_support_dof])
    top, bot = tm.support_top, tm.support_bottom
    sup0 = tm.support_stiffness * (u0[top] - np.where(bot >= 0, u0[np.maximum(bot, 0)], 0.0))
    sup0[tm.gaps > 0] = P0
    out.contact_force[:, :, 0] = F0
    out.primary_force[:, :, 0] = vm.static_primary_forces
    ok = (mon >= 0) & (mon < len(pad0))
    out.pad_force[:, ok, 0] = pad0[mon[ok]]
    if 0 <= centre < tm.n_dof:
        out.rail_deflection[:, 0] = u0[centre]
    out.wheel_displacement[:, :, 0] = z0[vm.wheel_dofs].T
    n = len(pad0)
    for env, static in (
        (out.pad_force_envelope, pad0),
        (out.support_force_envelope, sup0),
        (out.rail_deflection_envelope, u0[tm.pad_rail_dof]),
    ):
        env[:, :] = np.maximum(env, 0.0)  # the track out of the first window is at rest
        env[:, k0 : k0 + n] = np.maximum(env[:, k0 : k0 + n], static[None, :])


def _carry(st, prev, ts, n: int, d0: int, k0: int, lanes: int):
    """The state of the previous window on the next one: DOFs by their route number, the
    track entering at rest, void forces by their support."""
    ts_old, d0_old, k0_old = prev
    P = banded.PAD
    n_old = st.u.shape[0] - 2 * P
    shift = d0 - d0_old

    def move(a):
        b = banded.aligned_zeros((n + 2 * P, lanes))
        lo, hi = max(0, -shift), min(n, n_old - shift)
        if hi > lo:
            b[P + lo : P + hi] = a[P + lo + shift : P + hi + shift]
        return b

    v = banded.aligned_zeros((len(ts.vdof) + 1, lanes))
    old_row = np.full(n_old + 1, len(ts_old.vdof), np.int64)
    old_row[ts_old.vdof] = np.arange(len(ts_old.vdof))
    g = ts.vdof + shift  # the new rows' DOFs in the old window's numbering
    inside = (g >= 0) & (g < n_old)
    v[:-1][inside] = st.v[old_row[g[inside]]]
    Pv = np.zeros((len(ts.void), lanes))
    Pp = np.zeros((len(ts.void), lanes))
    old = {int(j) + k0_old: q for q, j in enumerate(ts_old.void)}
    for q, j in enumerate(ts.void):
        if int(j) + k0 in old:
            Pv[q], Pp[q] = st.P[old[int(j) + k0]], st.P_prev[old[int(j) + k0]]
    return st._replace(u=move(st.u), u_prev=move(st.u_prev), v=v, P=Pv, P_prev=Pp)
