"""Wheel-rail contact laws: linearised Hertz (k_H) and nonlinear Hertz (C_H delta^1.5).

Compression delta = z_wheel - w_rail(x_c) - r(x_c) [m] (all positive downwards); the force
F [N] is positive in compression and never tension: F = 0 while delta <= 0 (loss of
contact). Within a time step the contact is condensed onto one scalar equation per wheel:
delta_i = d_i - sum_j c_ij F_j, where d_i is the compression the free (contact-force-less)
step would give and c_ij [m/N] the flexibility of wheels, rail and loaded element.
"""

from __future__ import annotations

import numpy as np

from .base.jit import njit

LAWS = ("linear", "hertz")
LINEAR, HERTZ = 0, 1


def check_law(contact: str) -> int:
    if contact not in LAWS:
        raise ValueError(f"contact = {contact!r} is not allowed; it must be one of {', '.join(LAWS)}")
    return LAWS.index(contact)


def force(delta, law: int, kh: float, ch: float):
    """Contact force for compression delta [m] -> [N] (zero in tension)."""
    d = np.maximum(np.asarray(delta, dtype=float), 0.0)
    return kh * d if law == LINEAR else ch * d**1.5


def static_compression(F: float, law: int, kh: float, ch: float) -> float:
    """Compression carrying a static force F [N] -> [m]."""
    return F / kh if law == LINEAR else (F / ch) ** (2.0 / 3.0)


@njit
def solve_scalar(d, c, law, kh, ch):
    """F >= 0 with F = law(d - c F): one wheel, c [m/N] the flexibility in series."""
    if d <= 0.0:
        return 0.0
    if law == 0:
        return kh * d / (1.0 + kh * c)
    # delta + c ch delta^1.5 = d: increasing and convex in delta, Newton from delta = d
    # approaches the root monotonically from above
    delta = d
    for _ in range(60):
        sq = np.sqrt(delta)
        h = delta + c * ch * delta * sq - d
        dh = 1.0 + 1.5 * c * ch * sq
        step = h / dh
        delta -= step
        if delta <= 0.0:
            delta = 1e-300
        if abs(step) <= 1e-15 * d:
            break
    return ch * delta * np.sqrt(delta)


@njit
def solve_wheels(d, cm, law, kh, ch, F):
    """Projected Gauss-Seidel for several wheels: F_i = law(d_i - sum_j cm_ij F_j), F >= 0.

    kh, ch are per wheel [N/m], [N/m^1.5]. cm is symmetric positive definite, so the
    iteration converges; the couplings between wheels are small (one wheelbase of rail), a
    few sweeps suffice.
    """
    nw = len(d)
    if nw == 1:
        F[0] = solve_scalar(d[0], cm[0, 0], law, kh[0], ch[0])
        return
    for _ in range(200):
        change = 0.0
        scale = 1e-30
        for i in range(nw):
            di = d[i]
            for j in range(nw):
                if j != i:
                    di -= cm[i, j] * F[j]
            fi = solve_scalar(di, cm[i, i], law, kh[i], ch[i])
            change = max(change, abs(fi - F[i]))
            scale = max(scale, abs(fi))
            F[i] = fi
        if change <= 1e-12 * scale:
            break


@njit
def solve_support(a, s, ke, b, gap):
    """P >= 0 of a unilateral support (a void of ``gap`` [m] closing): compression
    Delta = a - s P [m], P = 0 while Delta <= gap, else max(0, ke Delta - b) (a spring and a
    damper in Newmark's step: ke = k + 2 c / dt [N/m], b [N]); where that would push Delta
    below the gap, the contact holds at it: P = (a - gap) / s."""
    if a <= gap:
        return 0.0
    p = (ke * a - b) / (1.0 + ke * s)
    if p <= 0.0:
        return 0.0
    if a - s * p < gap:
        return (a - gap) / s
    return p


@njit
def solve_contacts(d, cm, nw, law, kh, ch, ke, b, gap, F):
    """Projected Gauss-Seidel for the wheels and the unilateral supports of one step.

    Unknowns 0 .. nw - 1 are wheel contact forces (F_i = law(d_i - sum_j cm_ij F_j)), the
    others support forces (railbook.contact.solve_support with their ke, b, gap). cm is
    symmetric positive semi-definite with a positive diagonal, so the iteration converges.
    """
    n = len(d)
    if n == nw:
        solve_wheels(d, cm, law, kh, ch, F)
        return
    # the unknowns carrying a force, in ascending order: a force of zero adds nothing to the
    # sums (most voids hang free of the rail), so a sweep costs n x (forces carried), not n^2
    act = np.empty(n, np.int64)
    m = 0
    for j in range(n):
        if F[j] != 0.0:
            act[m] = j
            m += 1
    for _ in range(500):
        change = 0.0
        scale = 1e-30
        for i in range(n):
            di = d[i]
            for a in range(m):
                j = act[a]
                if j != i:
                    di -= cm[i, j] * F[j]
            if i < nw:
                fi = solve_scalar(di, cm[i, i], law, kh[i], ch[i])
            else:
                q = i - nw
                fi = solve_support(di, cm[i, i], ke[q], b[q], gap[q])
            change = max(change, abs(fi - F[i]))
            scale = max(scale, abs(fi))
            if (fi != 0.0) != (F[i] != 0.0):
                m = _toggle(act, m, i)
            F[i] = fi
        if change <= 1e-12 * scale:
            break


@njit
def _toggle(act, m, i):
    """Insert ``i`` into (or remove it from) the ascending ``act[:m]``; the new count."""
    k = 0
    while k < m and act[k] < i:
        k += 1
    if k < m and act[k] == i:
        for a in range(k, m - 1):
            act[a] = act[a + 1]
        return m - 1
    for a in range(m, k, -1):
        act[a] = act[a - 1]
    act[k] = i
    return m + 1
