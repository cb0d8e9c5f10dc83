"""Direct time integration of the coupled vehicle-track system (Newmark, compiled loop).

The track is linear except for its voids, and its matrices never change during a passage
(within one window of the moving-window model, railbook.window). Newmark's average-
acceleration rule (beta = 1/4, gamma = 1/2: unconditionally stable, no numerical damping)
is integrated for the track in its equivalent two-step ("summed") form: the trapezoidal
rule written for displacements only (e.g. Hughes 1987, The Finite Element Method, ch. 9),

    K_eff u[n+1] = (8 M / dt^2 - 2 K) u[n] - (4 M / dt^2 - 2 C / dt + K) u[n-1]
                   + f[n+1] + 2 f[n] + f[n-1],     K_eff = K + 2 C / dt + 4 M / dt^2,

rearranged so that the mass matrix drops out of the step:

    u[n+1] = 2 u[n] - u[n-1] - K_eff^-1 (4 K u[n] + (4 / dt) C (u[n] - u[n-1])
                                         - 2 f[n] - f[n-1]) + K_eff^-1 f[n+1],

where f are the loads on the track: the wheels' contact forces N^T F on the rail and the
forces of the unilateral supports (voids). It equals Newmark's displacement form in exact
arithmetic (for a start from static equilibrium, u[-1] = u[0] and f[-1] = f[0]) and needs per
step one product with K (and the few dampers of C) and one banded solve. Velocities follow
from v[n+1] = 2 (u[n+1] - u[n]) / dt - v[n]. K_eff is factorised once (banded Cholesky,
kept by the track model). Each step solves the free track and vehicle (no contact force),
combines the precomputed influence columns K_eff^-1 N_i of the loaded element of each wheel
and K_eff^-1 (e_top - e_bottom) of each void, condenses the wheels' and voids' contacts onto
one small system (railbook.contact.solve_contacts) and adds the forces back. The vehicle (a
few degrees of freedom per car) keeps Newmark's displacement form.

**Lanes.** Every state array has a last dimension of lanes: independent passages that share
the track, vehicle, speed and so every matrix and influence column, but not their
irregularity (realisations of one case), at most railbook.banded.LANE_WIDTH of them. The
damping sums and the banded solve run over the lanes innermost through a buffer of their own
(railbook.banded.free_load_lanes and free_solve_lanes, vectorised), and so do the envelopes
of the pads; the time histories are held with the lanes innermost, in arrays aligned to
cache lines (railbook.banded.aligned_zeros). Each lane's arithmetic is the same as alone.

**Voids.** A support with a gap g > 0 has its spring k and damper c out of K and C; its
force is a unilateral contact: P = 0 while the compression Delta (top minus bottom DOF) is
at most g, and k (Delta - g) + c dDelta/dt >= 0 after (with Newmark's velocity, P = (k + 2c
/ dt) Delta[n+1] - k g - c (2 Delta[n] / dt + dDelta/dt[n])).

The compiled loop takes a few named structures (namedtuples, which numba compiles as
records): :class:`TrackSystem`, :class:`VehicleSystem`, :class:`ContactLaw`,
:class:`Excitation`, :class:`State`, :class:`Work`, :class:`Chunk` and :class:`Outputs`.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from . import banded
from .base.jit import njit
from .contact import solve_contacts, solve_wheels, static_compression
from .vehicle import static_state

#: Newmark's average-acceleration rule; the two-step form of the track holds for these only
BETA, GAMMA = 0.25, 0.5
#: the envelopes along the track (largest pad and support force, rail deflection) are updated
#: for the pads within this distance of a wheel only [m]: further away the wheels' static
#: basin has decayed by exp(-beta x) < 1e-11 on every bundled track (beta >= 1.1 /m) and the
#: waves they radiate are damped out; tests/test_line.py checks that the envelopes equal
#: those over every pad to round-off
ENVELOPE_REACH = 25.0

#: the factorised track: a tuple whose length is the bandwidth (banded.free_step), the rows
#: of K in band storage, the rows of the forward and backward substitution factors of K_eff,
#: the element influence columns (cols, lo), C in coordinate form (row, col, value; sorted by
#: row, then column), C's bandwidth (the length of the tuple ctag) and the rows of (4 / dt) C
#: in band storage (the lanes' damping sums, banded.free_load_lanes), the rail DOFs of each
#: element, the two DOFs of every pad, every pad's stiffness and damping
#: [N/m, N s/m], every support's top and bottom DOF (-1: ground), stiffness and damping and
#: those of the support-force envelope (0 for a void's, whose force is its contact's); the
#: voids: their support index, gap [m], k + 2c/dt [N/m] and influence columns
#: K_eff^-1 (e_top - e_bottom) on a window (ucols, ulo)
TrackSystem = namedtuple(
    "TrackSystem",
    [
        "tag",
        "Kr",
        "LfT",
        "LbT",
        "cols",
        "lo",
        "Crow",
        "Ccol",
        "Cval",
        "ctag",
        "Cr",
        "elem_dofs",
        "pad_rail",
        "pad_support",
        "kp",
        "cp",
        "sup_top",
        "sup_bot",
        "sup_k",
        "sup_c",
        "env_k",
        "env_c",
        "void",
        "void_gap",
        "void_ke",
        "ucols",
        "ulo",
        "vdof",
        "vrow",
    ],
)
#: the vehicle: M, C [kg, N s/m], H = (K + a1 C + a0 M)^-1, gravity loads [N], first and
#: last + 1 DOF of the independent block (car) each DOF belongs to, the DOF of each wheel,
#: and per wheel the primary suspension: the row of vehicle DOFs giving its top point
#: (primary_top), k1 [N/m], c1 [N s/m], whether there is one (has_primary) and the static
#: force [N] reported when there is none
VehicleSystem = namedtuple(
    "VehicleSystem",
    [
        "M",
        "C",
        "H",
        "gravity",
        "block_lo",
        "block_hi",
        "wheel_dofs",
        "primary_top",
        "k1",
        "c1",
        "has_primary",
        "static_primary",
    ],
)
#: contact law (0 linear, 1 Hertz) and per wheel k_H [N/m] and C_H [N/m^1.5]
ContactLaw = namedtuple("ContactLaw", ["law", "kh", "ch"])
#: per wheel and step: loaded element, its deflection shape functions at the contact point,
#: its local flexibility [m/N] (all shared by the lanes) and per lane the irregularity under
#: the wheel (rail and wheel defects) [m], shape (wheel, step, lane); per step, the first and
#: last + 1 pad (of the passage's, not a window's) within ENVELOPE_REACH of a wheel: only
#: their envelopes can grow
Excitation = namedtuple("Excitation", ["elem", "Nw", "alpha", "r", "pad_lo", "pad_hi"])
#: track displacements now and one step back (n + 2 PAD, lanes; padded with banded.PAD zeros
#: on either side for banded.free_step: DOF i at row PAD + i), velocities (n, lanes), vehicle
#: z, zdot, zddot (nv, lanes), wheel contact forces now and one step back (nw, lanes), void
#: forces now and one step back (n_voids, lanes)
State = namedtuple("State", ["u", "u_prev", "v", "z", "zd", "zdd", "F", "F_prev", "P", "P_prev"])
#: the loop's scratch arrays (the loop allocates nothing): the next track displacements
#: (padded like State.u), the free-step right-hand side (n, lanes) and one lane's solution
#: (n, 1; the lanes kernel solves in B), the wheels' influence windows Y and their first
#: DOFs, the vehicle's free
#: right-hand side and state (nv, lanes), the free compressions (unknowns, lanes), the
#: coupling matrix of the unknowns, one lane's compressions and forces, the voids' b terms,
#: the lanes solve's buffer (railbook.banded.lanes_buffer), a chunk's envelopes of the pads'
#: forces, rail deflections and support forces (3, pads, lanes)
Work = namedtuple(
    "Work", ["u_next", "r", "x", "Y", "ylo", "rv", "zfree", "d", "cm", "d1", "f1", "vb", "B", "env"]
)
#: steps s0 + 1 ... s1 of a passage, on a model whose first element is the passage's element
#: elem_offset and whose first pad its pad pad_offset (0, 0 for the whole route); the
#: monitored pads' local indices (-1: not in the model) and the rail DOF whose deflection is
#: recorded (-1: none)
Chunk = namedtuple("Chunk", ["s0", "s1", "elem_offset", "pad_offset", "monitored", "centre"])
#: per lane: contact force, primary force (lane, wheel, step) [N], monitored pad forces
#: (lane, pad, step) [N], centre rail deflection (lane, step) [m], wheel displacement (lane,
#: wheel, step) [m]; and along the track, the largest force of every pad and of every support
#: and the largest rail deflection at every pad over the passage (lane, pad) [N, N, m]
Outputs = namedtuple(
    "Outputs",
    [
        "contact_force",
        "primary_force",
        "pad_force",
        "rail_deflection",
        "wheel_displacement",
        "pad_force_envelope",
        "support_force_envelope",
        "rail_deflection_envelope",
    ],
)


def newmark_constants(dt: float, beta: float = BETA, gamma: float = GAMMA) -> np.ndarray:
    """a0..a5 of Newmark's displacement form (Bathe's notation)."""
    return np.array(
        [
            1.0 / (beta * dt * dt),
            gamma / (beta * dt),
            1.0 / (beta * dt),
            0.5 / beta - 1.0,
            gamma / beta - 1.0,
            0.5 * dt * (gamma / beta - 2.0),
        ]
    )


@njit
def _step_loop(trk, veh, con, exc, st, wk, out, ch, dt, c, ltag, vtag):  # noqa: C901 - one step, written out
    # ltag, vtag: tuples whose lengths are constants of each compiled specialisation (numba
    # folds len() of a tuple and prunes the branches it decides): one lane (1) or several
    # (0); voids (1) or none (0), whose code is then not compiled at all
    v, z, zd, zdd, F, F_prev, Pv, Pv_prev = st.v, st.z, st.zd, st.zdd, st.F, st.F_prev, st.P, st.P_prev
    cols, lo, elem_dofs = trk.cols, trk.lo, trk.elem_dofs
    Crow, Ccol, Cval = trk.Crow, trk.Ccol, trk.Cval
    Mv, Cv, Hv, fg = veh.M, veh.C, veh.H, veh.gravity
    wheel_dofs, block_lo, block_hi = veh.wheel_dofs, veh.block_lo, veh.block_hi
    elem, Nw, alpha, rw = exc.elem, exc.Nw, exc.alpha, exc.r
    n = wk.r.shape[0]
    L = len(ltag) if len(ltag) else wk.r.shape[1]
    nv = z.shape[0]
    nw = len(wheel_dofs)
    nu = len(trk.void)
    a0, a2, a3 = c[0], c[2], c[3]
    a1, a4, a5 = c[1], c[4], c[5]
    c4 = 4.0 / dt
    two_dt = 2.0 / dt
    P = banded.PAD
    eo = ch.elem_offset
    U, Up, Un = st.u, st.u_prev, wk.u_next
    r, x, Y, ylo, rv, zfree = wk.r, wk.x, wk.Y, wk.ylo, wk.rv, wk.zfree
    cm, d1, f1, vb = wk.cm, wk.d1, wk.f1, wk.vb
    W = cols.shape[2]
    WU = trk.ucols.shape[1]
    npad = len(trk.pad_rail)
    vrow = trk.vrow
    kp, cp, pad_rail, pad_support = trk.kp, trk.cp, trk.pad_rail, trk.pad_support
    sup_top, sup_bot = trk.sup_top, trk.sup_bot
    sk, sc = trk.env_k, trk.env_c
    if len(vtag):  # the coupling of the voids among themselves: the same at every step
        for q in range(nu):
            top, bot = trk.sup_top[trk.void[q]], trk.sup_bot[trk.void[q]]
            for q2 in range(nu):
                g = 0.0
                it, ib = top - trk.ulo[q2], bot - trk.ulo[q2]
                if 0 <= it < WU:
                    g += trk.ucols[q2, it]
                if bot >= 0 and 0 <= ib < WU:
                    g -= trk.ucols[q2, ib]
                cm[nw + q, nw + q2] = g
    if len(ltag):  # where the loads of the wheels and voids are added to the free step's rhs
        rx = r
    else:
        rx = wk.B[P : P + n, banded.X_COLUMN : banded.X_COLUMN + L]
    env, po = wk.env, ch.pad_offset
    env[:] = -np.inf
    for s in range(ch.s0 + 1, ch.s1 + 1):
        # free track: u_free = 2 u - u_prev - K_eff^-1 (4 K u + 4/dt C (u - u_prev) - 2 f[n] - f[n-1])
        if len(ltag):
            for i in range(n):
                r[i, 0] = 0.0
            for p in range(len(Cval)):
                j = P + Ccol[p]
                r[Crow[p], 0] += c4 * Cval[p] * (U[j, 0] - Up[j, 0])
        else:  # the same sums, row by row, into the lanes buffer's right-hand sides (rx)
            banded.free_load_lanes(trk.ctag, trk.Cr, U, Up, wk.B)
        sp1 = max(s - 2, 0)  # f[-1] = f[0]: the static start
        for w in range(nw):
            e0 = elem[w, s - 1] - eo
            e1 = elem[w, sp1] - eo
            for k in range(4):
                for lane in range(L):
                    rx[elem_dofs[e0, k], lane] -= 2.0 * Nw[w, s - 1, k] * F[w, lane]
                    rx[elem_dofs[e1, k], lane] -= Nw[w, sp1, k] * F_prev[w, lane]
        if len(vtag):
            for q in range(nu):  # a void's force pushes its top up and its bottom down
                top, bot = trk.sup_top[trk.void[q]], trk.sup_bot[trk.void[q]]
                for lane in range(L):
                    g = 2.0 * Pv[q, lane] + Pv_prev[q, lane]
                    rx[top, lane] += g
                    if bot >= 0:
                        rx[bot, lane] -= g
        if len(ltag):
            banded.free_step(
                trk.tag, trk.Kr, trk.LfT, trk.LbT, U.reshape(U.shape[0]), r.reshape(n), x.reshape(n)
            )
            for i in range(n):
                Un[P + i, 0] = 2.0 * U[P + i, 0] - Up[P + i, 0] - x[i, 0]
        else:
            banded.free_solve_lanes(trk.tag, trk.Kr, trk.LfT, trk.LbT, Up, Un, wk.B)
        # free vehicle (Newmark's displacement form, per independent block)
        for i in range(nv):
            for lane in range(L):
                a = fg[i]
                for j in range(block_lo[i], block_hi[i]):
                    a += Mv[i, j] * (a0 * z[j, lane] + a2 * zd[j, lane] + a3 * zdd[j, lane])
                    a += Cv[i, j] * (a1 * z[j, lane] + a4 * zd[j, lane] + a5 * zdd[j, lane])
                rv[i, lane] = a
        for i in range(nv):
            for lane in range(L):
                a = 0.0
                for j in range(block_lo[i], block_hi[i]):
                    a += Hv[i, j] * rv[j, lane]
                zfree[i, lane] = a
        # influence of a unit contact force at each wheel: K_eff^-1 N from the
        # precomputed (truncated, exact to round-off) element columns (shared by the lanes)
        for w in range(nw):
            e = elem[w, s] - eo
            for i in range(ylo[w], ylo[w] + W):
                Y[w, i] = 0.0
            ylo[w] = lo[e]
            for i in range(W):
                Y[w, lo[e] + i] = (
                    Nw[w, s, 0] * cols[e, 0, i]
                    + Nw[w, s, 1] * cols[e, 1, i]
                    + Nw[w, s, 2] * cols[e, 2, i]
                    + Nw[w, s, 3] * cols[e, 3, i]
                )
        # the coupling of the unknowns: wheels, then voids (shared by the lanes)
        for i in range(nw):
            e = elem[i, s] - eo
            for j in range(nw):
                g = 0.0
                for k in range(4):
                    g += Nw[i, s, k] * Y[j, elem_dofs[e, k]]
                cm[i, j] = Hv[wheel_dofs[i], wheel_dofs[j]] + g
            cm[i, i] += alpha[i, s]
            if len(vtag):
                for q in range(nu):  # a void's force lifts the rail: -N . G_q
                    g = 0.0
                    for k in range(4):
                        dof = elem_dofs[e, k] - trk.ulo[q]
                        if 0 <= dof < WU:
                            g += Nw[i, s, k] * trk.ucols[q, dof]
                    cm[i, nw + q] = -g
                    cm[nw + q, i] = -g
        # free compressions and the forces, lane by lane
        for lane in range(L):
            for i in range(nw):
                e = elem[i, s] - eo
                wr = 0.0
                for k in range(4):
                    wr += Nw[i, s, k] * Un[P + elem_dofs[e, k], lane]
                d1[i] = zfree[wheel_dofs[i], lane] - wr - rw[i, s, lane]
                f1[i] = F[i, lane]
            if len(vtag):
                for q in range(nu):
                    sup = trk.void[q]
                    top, bot = trk.sup_top[sup], trk.sup_bot[sup]
                    dn = U[P + top, lane] - U[P + bot, lane]  # bot = -1: a zero of the padding
                    vn = v[vrow[top], lane] - v[vrow[bot], lane]
                    d1[nw + q] = Un[P + top, lane] - Un[P + bot, lane]
                    vb[q] = trk.sup_k[sup] * trk.void_gap[q] + trk.sup_c[sup] * (two_dt * dn + vn)
                    f1[nw + q] = Pv[q, lane]
                solve_contacts(d1, cm, nw, con.law, con.kh, con.ch, trk.void_ke, vb, trk.void_gap, f1)
            else:  # what solve_contacts does without voids
                solve_wheels(d1, cm, con.law, con.kh, con.ch, f1)
            for w in range(nw):
                F_prev[w, lane] = F[w, lane]
                F[w, lane] = f1[w]
            if len(vtag):
                for q in range(nu):
                    Pv_prev[q, lane] = Pv[q, lane]
                    Pv[q, lane] = f1[nw + q]
        # add the forces back; velocities; shift the track state
        for w in range(nw):
            for i in range(ylo[w], ylo[w] + W):
                y = Y[w, i]
                for lane in range(L):
                    Un[P + i, lane] += F[w, lane] * y
        if len(vtag):
            for q in range(nu):
                carried = False  # a void hanging free in every lane adds nothing
                for lane in range(L):
                    carried = carried or Pv[q, lane] != 0.0
                if not carried:
                    continue
                for i in range(WU):
                    y = trk.ucols[q, i]
                    for lane in range(L):
                        Un[P + trk.ulo[q] + i, lane] -= Pv[q, lane] * y
        vdof = trk.vdof
        for q in range(len(vdof)):
            j = P + vdof[q]
            for lane in range(L):
                v[q, lane] = two_dt * (Un[j, lane] - U[j, lane]) - v[q, lane]
        U, Up, Un = Un, U, Up
        # vehicle update
        for lane in range(L):
            for i in range(nv):
                val = zfree[i, lane]
                for w in range(nw):
                    val -= F[w, lane] * Hv[i, wheel_dofs[w]]
                anew = a0 * (val - z[i, lane]) - a2 * zd[i, lane] - a3 * zdd[i, lane]
                zd[i, lane] += dt * ((1.0 - GAMMA) * zdd[i, lane] + GAMMA * anew)
                zdd[i, lane] = anew
                z[i, lane] = val
        # outputs of step s (written here, not in a function of their own: numba compiles
        # the loop faster)
        for lane in range(L):
            for w in range(nw):
                out.contact_force[lane, w, s] = F[w, lane]
                out.wheel_displacement[lane, w, s] = z[wheel_dofs[w], lane]
                if veh.has_primary[w]:
                    top = 0.0
                    top_d = 0.0
                    for j in range(nv):
                        top += veh.primary_top[w, j] * z[j, lane]
                        top_d += veh.primary_top[w, j] * zd[j, lane]
                    out.primary_force[lane, w, s] = veh.k1[w] * (top - z[wheel_dofs[w], lane]) + veh.c1[w] * (
                        top_d - zd[wheel_dofs[w], lane]
                    )
                else:
                    out.primary_force[lane, w, s] = veh.static_primary[w]
            for m in range(len(ch.monitored)):
                p = ch.monitored[m]
                if p >= 0:
                    pr, ps = pad_rail[p], pad_support[p]
                    du = U[P + pr, lane] - U[P + ps, lane]
                    out.pad_force[lane, m, s] = kp[p] * du + cp[p] * (v[vrow[pr], lane] - v[vrow[ps], lane])
            if ch.centre >= 0:
                out.rail_deflection[lane, s] = U[P + ch.centre, lane]
        # the envelopes of the pads within reach, every lane of a pad at once (wk.env, merged
        # into out's after the chunk: a maximum in any order is the same)
        for p in range(max(exc.pad_lo[s] - po, 0), min(exc.pad_hi[s] - po, npad)):
            pr, ps = pad_rail[p], pad_support[p]
            top, bot = sup_top[p], sup_bot[p]  # bot = -1: ground (a zero of U's padding and v's last row)
            kpp, cpp, skp, scp = kp[p], cp[p], sk[p], sc[p]  # sk, sc = 0 for a void: its contact force, below
            ur_, us_, ut_, ub_ = U[P + pr], U[P + ps], U[P + top], U[P + bot]
            vr_, vs_, vt_, vb_ = v[vrow[pr]], v[vrow[ps]], v[vrow[top]], v[vrow[bot]]
            penv, denv, senv = env[0, p], env[1, p], env[2, p]
            for lane in range(L):
                ur = ur_[lane]
                f = kpp * (ur - us_[lane]) + cpp * (vr_[lane] - vs_[lane])
                penv[lane] = max(penv[lane], f)
                denv[lane] = max(denv[lane], ur)
                fs = skp * (ut_[lane] - ub_[lane]) + scp * (vt_[lane] - vb_[lane])
                senv[lane] = max(senv[lane], fs)
        if len(vtag):
            for q in range(nu):  # a void's force is its contact force, not its spring's
                senv = env[2, trk.void[q]]
                for lane in range(L):
                    if Pv[q, lane] > senv[lane]:
                        senv[lane] = Pv[q, lane]
    for p in range(npad):
        for lane in range(L):
            out.pad_force_envelope[lane, po + p] = max(out.pad_force_envelope[lane, po + p], env[0, p, lane])
            out.rail_deflection_envelope[lane, po + p] = max(
                out.rail_deflection_envelope[lane, po + p], env[1, p, lane]
            )
            out.support_force_envelope[lane, po + p] = max(
                out.support_force_envelope[lane, po + p], env[2, p, lane]
            )
    return U, Up  # the buffers now holding the last two displacements


def track_system(tm, dt: float, all_velocities: bool = False) -> TrackSystem:
    """The factorised track for time step dt [s] (``all_velocities``: carry every DOF's
    velocity, for energy checks; otherwise those of the pads and supports only).

    The factorisation is kept by the track model (TrackModel.step_factors): a sweep over seeds
    and profiles at one speed factorises once per process. So is the system: the models that
    share what they keep (railbook.window's, whose voids differ only in depth) share it, each
    with its own gaps.
    """
    key = ("system", float(dt), bool(all_velocities))
    kept = tm._kept.get(key)
    void = np.flatnonzero(tm.gaps > 0)
    if kept is None or not np.array_equal(kept.void, void):
        kept = tm._kept[key] = _track_system(tm, dt, all_velocities)
    gaps = np.asarray(tm.gaps[void], float)
    return kept if np.array_equal(kept.void_gap, gaps) else kept._replace(void_gap=gaps)


def _track_system(tm, dt: float, all_velocities: bool) -> TrackSystem:
    c = newmark_constants(dt)
    Lf, Lb, cols, lo, _ = tm.step_factors(c[0], c[1])
    bw = Lf.shape[0] - 1
    if bw > banded.MAX_BW:
        raise ValueError(
            f"track {tm.track.name!r}: its finite element model has bandwidth {bw}; the time "
            f"loop handles at most {banded.MAX_BW} (fewer DOFs per node or support)"
        )
    C = tm.C.tocsr(copy=True)
    C.sum_duplicates()  # canonical: a row's entries in ascending column order, no duplicates
    C = C.tocoo()
    cw = int(np.abs(C.col - C.row).max(initial=0))  # C's bandwidth
    void = np.flatnonzero(tm.gaps > 0)
    ucols, ulo = tm.void_columns(c[0], c[1]) if len(void) else (np.zeros((0, 1)), np.zeros(0, np.int64))
    n = tm.n_dof
    if all_velocities:
        vdof = np.arange(n)
    else:
        used = [tm.pad_rail_dof, tm.pad_support_dof, tm.support_top, tm.support_bottom]
        vdof = np.unique(np.concatenate(used))
        vdof = vdof[vdof >= 0]
    vrow = np.full(n + 1, len(vdof), np.int64)  # the last row: ground's zeros
    vrow[vdof] = np.arange(len(vdof))
    return TrackSystem(
        (0,) * bw,
        banded.band_rows(tm.K, bw),
        np.ascontiguousarray(Lf.T),
        np.ascontiguousarray(Lb.T),
        cols,
        lo,
        C.row.astype(np.int64),
        C.col.astype(np.int64),
        C.data.astype(float),
        (0,) * cw,
        banded.band_rows((4.0 / dt) * C, cw),
        np.asarray(tm.elem_dofs, np.int64),
        np.asarray(tm.pad_rail_dof, np.int64),
        np.asarray(tm.pad_support_dof, np.int64),
        np.asarray(tm.pad_stiffness, float),
        np.asarray(tm.pad_damping, float),
        np.asarray(tm.support_top, np.int64),
        np.asarray(tm.support_bottom, np.int64),
        np.asarray(tm.support_stiffness, float),
        np.asarray(tm.support_damping, float),
        np.where(tm.gaps > 0, 0.0, tm.support_stiffness),
        np.where(tm.gaps > 0, 0.0, tm.support_damping),
        void.astype(np.int64),
        np.asarray(tm.gaps[void], float),
        np.asarray(tm.support_stiffness[void] + 2.0 / dt * tm.support_damping[void], float),
        np.ascontiguousarray(ucols, float),
        np.asarray(ulo, np.int64),
        vdof.astype(np.int64),
        vrow,
    )


def vehicle_system(vm, dt: float) -> VehicleSystem:
    """The vehicle's matrices for time step dt [s] (see :class:`VehicleSystem`).

    Parameters
    ----------
    vm : railbook.vehicle.VehicleModel
    dt : float  [s]
    """
    c = newmark_constants(dt)
    H = np.linalg.inv(vm.K + c[1] * vm.C + c[0] * vm.M)
    nv = vm.M.shape[0]
    block_lo, block_hi = np.empty(nv, np.int64), np.empty(nv, np.int64)
    for a, b in zip(vm.blocks[:-1], vm.blocks[1:]):  # cars are independent: H is block diagonal
        block_lo[a:b], block_hi[a:b] = a, b
    return VehicleSystem(
        np.ascontiguousarray(vm.M, float),
        np.ascontiguousarray(vm.C, float),
        H,
        np.asarray(vm.gravity_load, float),
        block_lo,
        block_hi,
        np.asarray(vm.wheel_dofs, np.int64),
        np.ascontiguousarray(vm.primary_top, float),
        vm.wheel_values("primary_stiffness"),
        vm.wheel_values("primary_damping"),
        np.asarray(vm.has_primary, np.bool_),
        vm.static_primary_forces,
    )


def contact_law(law: int, vm) -> ContactLaw:
    """Contact law and the per-wheel constants of a vehicle model."""
    return ContactLaw(int(law), vm.wheel_values("hertz_stiffness"), vm.wheel_values("hertz_coefficient"))


# --- the static start -------------------------------------------------------------------------
#: most active-set iterations of the static start with voids (each closes or opens at least
#: one void, so at most twice the number of voids are needed)
STATIC_ITERATIONS = 100


def static_start(tm, vm, elem0, Nw0, alpha0, r0, law: int):
    """The static state a passage starts from: each wheel carrying its F0 on the rail.

    With voids (supports with a gap), the supports whose gap the static load closes carry
    k (Delta - g); the others nothing (an active set, iterated until it no longer changes).

    Parameters
    ----------
    tm : railbook.track.TrackModel
    vm : railbook.vehicle.VehicleModel
    elem0 : ndarray (n_wheels,) of int  loaded element of each wheel
    Nw0 : ndarray (n_wheels, 4)  its shape functions at the contact point
    alpha0 : ndarray (n_wheels,)  [m/N]  local flexibility of the loaded element
    r0 : ndarray (n_wheels, lanes)  [m]  irregularity under each wheel
    law : int  contact law (railbook.contact.LINEAR or HERTZ)

    Returns
    -------
    u0 : ndarray (n_dof,)  [m]  track displacements
    z0 : ndarray (n_vehicle_dof, lanes)  [m]  vehicle displacements
    F0 : ndarray (n_wheels,)  [N]  contact forces (the static wheel loads)
    P0 : ndarray (n_voids,)  [N]  the forces of the voids' supports
    """
    F0 = vm.static_wheel_loads
    load = np.zeros(tm.n_dof)
    for k in range(vm.n_wheels):
        np.add.at(load, tm.elem_dofs[elem0[k]], Nw0[k] * F0[k])
    void = np.flatnonzero(tm.gaps > 0)
    u0 = tm.static_solve(load)
    P0 = np.zeros(len(void))
    if len(void):
        u0, P0 = _static_with_voids(tm, void, load, u0)
    w_rail0 = np.einsum("wk,wk->w", Nw0, u0[tm.elem_dofs[elem0]]) + alpha0 * F0
    delta0 = np.array(
        [static_compression(f, law, v.hertz_stiffness, v.hertz_coefficient) for f, v in zip(F0, vm.vehicles)]
    )
    r0 = np.asarray(r0, float).reshape(vm.n_wheels, -1)
    z0 = np.stack([static_state(vm, w_rail0 + r0[:, lane] + delta0) for lane in range(r0.shape[1])], axis=1)
    return u0, z0, F0, P0


def _static_with_voids(tm, void, load, u):
    """The active-set iteration of :func:`static_start` (see there)."""
    import scipy.sparse as sp

    top, bot = tm.support_top[void], tm.support_bottom[void]
    k, g = tm.support_stiffness[void], tm.gaps[void]

    def compression(u):
        return u[top] - np.where(bot >= 0, u[np.maximum(bot, 0)], 0.0)

    closed = compression(u) > g
    for _ in range(STATIC_ITERATIONS):
        if not closed.any():
            return u, np.zeros(len(void))
        rows, cols, vals = [], [], []
        rhs = load.copy()
        for q in np.flatnonzero(closed):
            pairs = [(top[q], 1.0)] + ([(bot[q], -1.0)] if bot[q] >= 0 else [])
            for i, si in pairs:
                rhs[i] += si * k[q] * g[q]
                for j, sj in pairs:
                    rows.append(i)
                    cols.append(j)
                    vals.append(si * sj * k[q])
        extra = sp.csr_matrix((vals, (rows, cols)), shape=tm.K.shape)
        from . import banded as bd

        L = bd.cholesky(tm.K + extra, tm.bandwidth)
        u = bd.solve(L, rhs)
        now = compression(u) > g
        if np.array_equal(now, closed):
            return u, np.where(closed, k * (compression(u) - g), 0.0)
        closed = now
    raise RuntimeError("the static start with voids did not settle (an active set that cycles)")


# --- running -------------------------------------------------------------------------------------
def initial_state(u0, z0, F0, P0, lanes: int, n_velocities: int) -> State:
    """The State of a static start, the same for every lane but the vehicle's z0 (nv, lanes);
    ``n_velocities`` rows of velocities (TrackSystem.vdof) and ground's zeros."""
    P = banded.PAD
    n = len(u0)
    u = banded.aligned_zeros((n + 2 * P, lanes))
    u[P : P + n] = np.asarray(u0, float)[:, None]
    F = np.repeat(np.asarray(F0, float)[:, None], lanes, axis=1)
    Pv = np.repeat(np.asarray(P0, float)[:, None], lanes, axis=1)
    z = np.ascontiguousarray(np.asarray(z0, float).reshape(len(z0), -1) * np.ones((1, lanes)))
    return State(
        u,
        banded.aligned_copy(u),
        banded.aligned_zeros((n, lanes)),
        z,
        np.zeros_like(z),
        np.zeros_like(z),
        F,
        F.copy(),
        Pv,
        Pv.copy(),
    )


def work_arrays(n: int, nv: int, nw: int, nu: int, lanes: int, n_pads: int) -> Work:
    """The loop's scratch arrays (railbook.integration.Work)."""
    P = banded.PAD
    m = nw + nu
    B = banded.lanes_buffer(n, lanes)
    return Work(
        banded.aligned_zeros((n + 2 * P, lanes)),
        np.empty((n, lanes)),
        np.empty((n, lanes)) if lanes == 1 else np.empty((1, 1)),
        np.zeros((nw, n)),
        np.zeros(nw, np.int64),
        np.empty((nv, lanes)),
        np.empty((nv, lanes)),
        np.empty((m, lanes)),
        np.empty((m, m)),
        np.empty(m),
        np.empty(m),
        np.empty(max(nu, 1)),
        B,
        banded.aligned_zeros((3, n_pads, lanes)),
    )


def outputs(lanes: int, nw: int, ns1: int, n_monitored: int, n_pads: int) -> Outputs:
    """Output arrays of a passage of ``ns1`` steps (column 0: the static start), indexed as
    Outputs says (lane first). The time histories are held with the lanes innermost and seen
    through a view: a step's lanes lie side by side, where the loop writes them (lane first,
    each lane's history was a stream of its own: 16 lanes, 16 streams per output, and the
    outputs took 14 % of a lane's cycles against 0.7 % of a passage's alone)."""

    def history(*shape):
        return np.moveaxis(np.zeros((*shape, lanes)), -1, 0)

    return Outputs(
        history(nw, ns1),
        history(nw, ns1),
        history(n_monitored, ns1),
        history(ns1),
        history(nw, ns1),
        np.full((lanes, n_pads), -np.inf),
        np.full((lanes, n_pads), -np.inf),
        np.full((lanes, n_pads), -np.inf),
    )


def excitation(elem, Nw, alpha, r, xw, x_pads, envelope_from: int = 0) -> Excitation:
    """The Excitation of a passage, contiguous, ``r`` with a lanes dimension (wheel, step,
    lane); the pads within ENVELOPE_REACH of the wheels at ``xw`` [m] (pads at ``x_pads``),
    none before step ``envelope_from`` (a run-in: its envelopes are not kept)."""
    r = np.asarray(r, float)
    if r.ndim == 2:
        r = r[:, :, None]
    lo = np.searchsorted(x_pads, np.min(xw, axis=0) - ENVELOPE_REACH, side="left")
    hi = np.searchsorted(x_pads, np.max(xw, axis=0) + ENVELOPE_REACH, side="right")
    hi[:envelope_from] = lo[:envelope_from]
    return Excitation(
        np.ascontiguousarray(elem, np.int64),
        np.ascontiguousarray(Nw, float),
        np.ascontiguousarray(alpha, float),
        np.ascontiguousarray(r),
        lo.astype(np.int64),
        hi.astype(np.int64),
    )


def run_chunk(trk, veh, con, exc, st, wk, out, chunk, dt) -> State:
    """Integrate the steps of ``chunk``; returns the State after them."""
    lanes = st.u.shape[1]
    ltag = (0,) if lanes == 1 else ()  # one lane: a constant of the compiled loop
    vtag = (0,) if len(trk.void) else ()  # voids: their code compiled only for tracks that have them
    c = newmark_constants(dt)
    try:
        U, Up = _step_loop(trk, veh, con, exc, st, wk, out, chunk, float(dt), c, ltag, vtag)
    except SystemError as error:
        raise signal_in(error) from None
    return st._replace(u=U, u_prev=Up)


def signal_in(error: SystemError) -> BaseException:
    """The KeyboardInterrupt (Ctrl-C, or the command line's SIGTERM) that ``error`` wraps, else
    ``error`` itself: a signal whose handler raises while numba's compiled loop calls back into
    Python (unpickling a constant) comes out as a SystemError ("returned a result with an
    exception set"), the interrupt in its chain."""
    cause = error
    while cause is not None and not isinstance(cause, KeyboardInterrupt):
        cause = cause.__cause__ or cause.__context__
    return error if cause is None else cause
