"""Direct time integration of the coupled vehicle-track system (Newmark, compiled loop).

The track is linear and its matrices never change during a passage: the effective
stiffness K + a1 C + a0 M is factorised once (banded Cholesky). Each step solves the free
track and vehicle (no contact force), combines the precomputed influence columns
K_eff^-1 N_i of the loaded element of each wheel, condenses the contact onto one scalar equation per wheel (contact.solve_wheels) and adds
the contact forces back. Newmark's average-acceleration rule (beta = 1/4, gamma = 1/2) is
unconditionally stable and adds no numerical damping; HHT-alpha is not needed because the
track dampers remove the high-frequency content of the contact.
"""

from __future__ import annotations

import numpy as np

from . import banded
from ._jit import njit
from .contact import solve_wheels

BETA, GAMMA = 0.25, 0.5


def newmark_constants(dt: float, beta: float = BETA, gamma: float = GAMMA) -> np.ndarray:
    """a0..a5 of Newmark's displacement form (Bathe's notation)."""
    return np.array([1.0 / (beta * dt * dt), gamma / (beta * dt), 1.0 / (beta * dt),
                     0.5 / beta - 1.0, gamma / beta - 1.0, 0.5 * dt * (gamma / beta - 2.0)])


@njit
def _step_loop(L, cols, lo, Mp, Mi, Md, Cp, Ci, Cd, u, v, acc,
               Mv, Cv, Hv, fg, z, zd, zdd, wheel_dofs, bogie_dofs,
               elem_dofs, elem, Nw, alpha, rw,
               law, kh, ch, k1, c1, static_primary, dt, gamma, c,
               pad_r, pad_s, kp, cp, centre_dof,
               F_out, P_out, pad_out, w_out, zw_out):
    n = len(u)
    nv = len(z)
    nw = len(wheel_dofs)
    ns = F_out.shape[1] - 1
    a0, a1, a2, a3, a4, a5 = c[0], c[1], c[2], c[3], c[4], c[5]
    t1 = np.empty(n)
    t2 = np.empty(n)
    rhs = np.empty(n)
    ufree = np.empty(n)
    unew = np.empty(n)
    W = cols.shape[2]
    Y = np.zeros((nw, n))
    ylo = np.zeros(nw, np.int64)
    rv = np.empty(nv)
    zfree = np.empty(nv)
    d = np.empty(nw)
    cm = np.empty((nw, nw))
    F = np.zeros(nw)
    for s in range(1, ns + 1):
        # free track
        for i in range(n):
            t1[i] = a0 * u[i] + a2 * v[i] + a3 * acc[i]
            t2[i] = a1 * u[i] + a4 * v[i] + a5 * acc[i]
            rhs[i] = 0.0
        banded.csr_matvec_add(Mp, Mi, Md, t1, rhs)
        banded.csr_matvec_add(Cp, Ci, Cd, t2, rhs)
        banded.chol_solve(L, rhs, ufree, 0)
        # free vehicle
        for i in range(nv):
            acc_i = fg[i]
            for j in range(nv):
                acc_i += Mv[i, j] * (a0 * z[j] + a2 * zd[j] + a3 * zdd[j])
                acc_i += Cv[i, j] * (a1 * z[j] + a4 * zd[j] + a5 * zdd[j])
            rv[i] = acc_i
        for i in range(nv):
            acc_i = 0.0
            for j in range(nv):
                acc_i += Hv[i, j] * rv[j]
            zfree[i] = acc_i
        # influence of a unit contact force at each wheel: K_eff^-1 N from the
        # precomputed (truncated, exact to round-off) element columns
        for w in range(nw):
            e = elem[w, s]
            for i in range(ylo[w], ylo[w] + W):
                Y[w, i] = 0.0
            ylo[w] = lo[e]
            for i in range(W):
                Y[w, lo[e] + i] = (Nw[w, s, 0] * cols[e, 0, i] + Nw[w, s, 1] * cols[e, 1, i]
                                   + Nw[w, s, 2] * cols[e, 2, i] + Nw[w, s, 3] * cols[e, 3, i])
        # condensed contact equations
        for i in range(nw):
            e = elem[i, s]
            wr = 0.0
            for k in range(4):
                wr += Nw[i, s, k] * ufree[elem_dofs[e, k]]
            d[i] = zfree[wheel_dofs[i]] - wr - rw[i, s]
            for j in range(nw):
                g = 0.0
                for k in range(4):
                    g += Nw[i, s, k] * Y[j, elem_dofs[e, k]]
                cm[i, j] = Hv[wheel_dofs[i], wheel_dofs[j]] + g
            cm[i, i] += alpha[i, s]
        solve_wheels(d, cm, law, kh, ch, F)
        # add the contact forces back, update velocities and accelerations
        for i in range(n):
            unew[i] = ufree[i]
        for w in range(nw):
            for i in range(ylo[w], ylo[w] + W):
                unew[i] += F[w] * Y[w, i]
        for i in range(n):
            anew = a0 * (unew[i] - u[i]) - a2 * v[i] - a3 * acc[i]
            v[i] += dt * ((1.0 - gamma) * acc[i] + gamma * anew)
            acc[i] = anew
            u[i] = unew[i]
        for i in range(nv):
            val = zfree[i]
            for w in range(nw):
                val -= F[w] * Hv[i, wheel_dofs[w]]
            anew = a0 * (val - z[i]) - a2 * zd[i] - a3 * zdd[i]
            zd[i] += dt * ((1.0 - gamma) * zdd[i] + gamma * anew)
            zdd[i] = anew
            z[i] = val
        # outputs
        for w in range(nw):
            F_out[w, s] = F[w]
            zw_out[w, s] = z[wheel_dofs[w]]
            b = bogie_dofs[w]
            if b >= 0:
                P_out[w, s] = k1 * (z[b] - z[wheel_dofs[w]]) + c1 * (zd[b] - zd[wheel_dofs[w]])
            else:
                P_out[w, s] = static_primary
        for p in range(len(pad_r)):
            pad_out[p, s] = kp * (u[pad_r[p]] - u[pad_s[p]]) + cp * (v[pad_r[p]] - v[pad_s[p]])
        w_out[s] = u[centre_dof]


def integrate(L, cols, lo, M, C, u0, Mv, Cv, Kv, fg, z0, wheel_dofs, bogie_dofs, elem_dofs, elem, Nw,
              alpha, rw, law, kh, ch, k1, c1, static_primary, dt, pad_r, pad_s, kp, cp,
              centre_dof, return_state=False):
    """Run the step loop from a static state; returns the output arrays.

    Parameters
    ----------
    L : ndarray  lower banded Cholesky factor of K + a1 C + a0 M (see newmark_constants)
    cols, lo : ndarray  its element influence columns (banded.element_columns)
    M, C : scipy.sparse.csr_matrix  track mass [kg] and damping [N s/m]
    u0 : ndarray (n,)  static track displacements [m]
    Mv, Cv, Kv : ndarray (nv, nv)  vehicle matrices; fg : ndarray (nv,) gravity loads [N]
    z0 : ndarray (nv,)  static vehicle displacements [m]
    elem : ndarray (nw, ns + 1) of int  loaded element per wheel and step
    Nw : ndarray (nw, ns + 1, 4)  its deflection shape functions at the contact point
    alpha : ndarray (nw, ns + 1)  local flexibility of the loaded element [m/N]
    rw : ndarray (nw, ns + 1)  irregularity under each wheel [m]
    law : int  0 linear, 1 Hertz; kh [N/m], ch [N/m^1.5]
    dt : float  [s]
    pad_r, pad_s : ndarray of int  rail and support DOFs of the monitored pads

    return_state : bool  also return the final state {u, v, z, zd} (for energy checks)

    Returns
    -------
    F, P, pad, w, zw : contact force (nw, ns + 1) [N], primary force (nw, ns + 1) [N],
        pad force (np, ns + 1) [N], centre rail deflection (ns + 1,) [m], wheel
        displacement (nw, ns + 1) [m]; column 0 is the static state.
    """
    c = newmark_constants(dt)
    Hv = np.linalg.inv(Kv + c[1] * Cv + c[0] * Mv)
    nw, ns1 = rw.shape
    F = np.zeros((nw, ns1))
    P = np.zeros((nw, ns1))
    pad = np.zeros((len(pad_r), ns1))
    w = np.zeros(ns1)
    zw = np.zeros((nw, ns1))
    u, v, acc = u0.astype(float).copy(), np.zeros_like(u0, dtype=float), np.zeros_like(u0, dtype=float)
    z, zd, zdd = z0.astype(float).copy(), np.zeros(len(z0)), np.zeros(len(z0))
    _step_loop(L, cols, lo, M.indptr, M.indices, M.data, C.indptr, C.indices, C.data, u, v, acc,
               np.ascontiguousarray(Mv, float), np.ascontiguousarray(Cv, float), Hv,
               np.asarray(fg, float), z, zd, zdd, np.asarray(wheel_dofs, np.int64),
               np.asarray(bogie_dofs, np.int64), np.asarray(elem_dofs, np.int64),
               np.asarray(elem, np.int64), np.ascontiguousarray(Nw), np.ascontiguousarray(alpha),
               np.ascontiguousarray(rw), int(law), float(kh), float(ch), float(k1), float(c1),
               float(static_primary), float(dt), 0.5, c, np.asarray(pad_r, np.int64),
               np.asarray(pad_s, np.int64), float(kp), float(cp), int(centre_dof), F, P, pad, w, zw)
    if return_state:
        return F, P, pad, w, zw, {"u": u, "v": v, "z": z, "zd": zd}
    return F, P, pad, w, zw
