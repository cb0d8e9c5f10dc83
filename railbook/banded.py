"""Banded linear algebra kernels (compiled with numba where available).

Storage conventions:

- *lower Cholesky* ``L`` of shape (bw + 1, n): ``L[k, j]`` is the factor entry (j + k, j),
  as returned by ``scipy.linalg.cholesky_banded(..., lower=True)``;
- *full band* ``ab`` of shape (2 bw + 1, n): ``ab[bw + i - j, j]`` is entry (i, j), as
  ``scipy.linalg.solve_banded`` takes it.
"""

from __future__ import annotations

import numpy as np

from .base.jit import njit


def lower_band(A, bw: int) -> np.ndarray:
    """Lower band storage (bw + 1, n) of a symmetric sparse matrix."""
    coo = A.tocoo()
    keep = coo.row >= coo.col
    ab = np.zeros((bw + 1, A.shape[0]))
    ab[coo.row[keep] - coo.col[keep], coo.col[keep]] = coo.data[keep]
    return ab


def cholesky(A, bw: int) -> np.ndarray:
    """Lower banded Cholesky factor (LAPACK's) of a symmetric positive definite sparse matrix."""
    import scipy.linalg

    return scipy.linalg.cholesky_banded(lower_band(A, bw), lower=True, check_finite=False)


def solve(L, b) -> np.ndarray:
    """Solve (L L^T) x = b with the factor of :func:`cholesky`; b may hold several columns."""
    import scipy.linalg

    return scipy.linalg.cho_solve_banded((L, True), b, check_finite=False)


def scaled_factors(L):
    """Forward and backward substitution factors with rows scaled by the reciprocal diagonal.

    From the factor of :func:`cholesky`: ``Lf[k, i] = L[i, i-k] / L[i, i]``
    and ``Lb[k, i] = L[i+k, i] / L[i, i]`` (row 0 of both: 1 / L[i, i]). With them each
    substitution step is ``x[i] = b[i] / L[i, i] - sum_k ...``, one dependent multiply-add per
    row (:func:`scaled_solve`).
    """
    bw = L.shape[0] - 1
    n = L.shape[1]
    d = 1.0 / L[0]
    Lf = np.zeros_like(L)
    Lb = np.zeros_like(L)
    Lf[0] = d
    Lb[0] = d
    for k in range(1, bw + 1):
        Lf[k, k:] = L[k, : n - k] * d[k:]
        Lb[k] = L[k] * d
    return Lf, Lb


@njit
def scaled_solve(Lf, Lb, b, x):
    """Solve (L L^T) x = b into x with the factors of :func:`scaled_factors`.

    The sums run from the oldest term to the newest, so the chain of dependent operations
    per row is one multiply-add.
    """
    bw = Lf.shape[0] - 1
    n = Lf.shape[1]
    for i in range(n):
        s = b[i] * Lf[0, i]
        for k in range(min(bw, i), 0, -1):
            s -= Lf[k, i] * x[i - k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i] * Lb[0, i]
        for k in range(min(bw, n - 1 - i), 0, -1):
            s -= Lb[k, i] * x[i + k]
        x[i] = s


#: largest bandwidth of the unrolled step kernel (free_step); wider models use the generic path
MAX_BW = 8
#: zeros on either side of the padded state vector free_step reads
PAD = MAX_BW


def band_rows(A, bw: int) -> np.ndarray:
    """Rows of a sparse matrix in band storage (n, 2 bw + 1): ``R[i, bw + j - i] = A[i, j]``."""
    coo = A.tocoo()
    R = np.zeros((A.shape[0], 2 * bw + 1))
    R[coo.row, bw + coo.col - coo.row] = coo.data
    return R


@njit
def free_step(tag, Kr, LfT, LbT, U, rex, x):
    """x = K_eff^-1 (4 K u + rex) for the free track step, K_eff = L L^T (banded.scaled_factors).

    ``len(tag)`` is the bandwidth bw (<= MAX_BW): a tuple, so that numba compiles one
    specialisation per bandwidth with every loop below unrolled. ``Kr`` (n, 2 bw + 1) holds
    the rows of K (column i - bw + k), ``LfT``, ``LbT`` (n, bw + 1) the rows of the scaled
    factors, ``U`` is u with PAD zeros on either side. The product with K is fused into the
    forward substitution; the window of u and the last bw results are carried in
    registers, so each row costs one dependent multiply-add of latency.
    """
    bw = len(tag)
    n = Kr.shape[0]
    # the window u[i - bw .. i + bw] at row 0 (the padding is zeros)
    m8 = m7 = m6 = m5 = m4 = m3 = m2 = m1 = c0 = p1 = p2 = p3 = p4 = p5 = p6 = p7 = p8 = 0.0
    x1 = x2 = x3 = x4 = x5 = x6 = x7 = x8 = 0.0
    c0 = U[PAD]
    if bw >= 2:
        p1 = U[PAD + 1]
    if bw >= 3:
        p2 = U[PAD + 2]
    if bw >= 4:
        p3 = U[PAD + 3]
    if bw >= 5:
        p4 = U[PAD + 4]
    if bw >= 6:
        p5 = U[PAD + 5]
    if bw >= 7:
        p6 = U[PAD + 6]
    if bw >= 8:
        p7 = U[PAD + 7]
    for i in range(n):
        kr = Kr[i]
        # the new window value u[i + bw]
        if bw == 1:
            p1 = U[PAD + i + 1]
        if bw == 2:
            p2 = U[PAD + i + 2]
        if bw == 3:
            p3 = U[PAD + i + 3]
        if bw == 4:
            p4 = U[PAD + i + 4]
        if bw == 5:
            p5 = U[PAD + i + 5]
        if bw == 6:
            p6 = U[PAD + i + 6]
        if bw == 7:
            p7 = U[PAD + i + 7]
        if bw == 8:
            p8 = U[PAD + i + 8]
        a = kr[bw] * c0
        if bw >= 8:
            a += kr[bw - 8] * m8 + kr[bw + 8] * p8
        if bw >= 7:
            a += kr[bw - 7] * m7 + kr[bw + 7] * p7
        if bw >= 6:
            a += kr[bw - 6] * m6 + kr[bw + 6] * p6
        if bw >= 5:
            a += kr[bw - 5] * m5 + kr[bw + 5] * p5
        if bw >= 4:
            a += kr[bw - 4] * m4 + kr[bw + 4] * p4
        if bw >= 3:
            a += kr[bw - 3] * m3 + kr[bw + 3] * p3
        if bw >= 2:
            a += kr[bw - 2] * m2 + kr[bw + 2] * p2
        if bw >= 1:
            a += kr[bw - 1] * m1 + kr[bw + 1] * p1
        lf = LfT[i]
        s = (4.0 * a + rex[i]) * lf[0]
        if bw >= 8:
            s -= lf[8] * x8
        if bw >= 7:
            s -= lf[7] * x7
        if bw >= 6:
            s -= lf[6] * x6
        if bw >= 5:
            s -= lf[5] * x5
        if bw >= 4:
            s -= lf[4] * x4
        if bw >= 3:
            s -= lf[3] * x3
        if bw >= 2:
            s -= lf[2] * x2
        s -= lf[1] * x1
        x[i] = s
        x8 = x7
        x7 = x6
        x6 = x5
        x5 = x4
        x4 = x3
        x3 = x2
        x2 = x1
        x1 = s
        m8 = m7
        m7 = m6
        m6 = m5
        m5 = m4
        m4 = m3
        m3 = m2
        m2 = m1
        m1 = c0
        c0 = p1
        p1 = p2
        p2 = p3
        p3 = p4
        p4 = p5
        p5 = p6
        p6 = p7
        p7 = p8
    x1 = x2 = x3 = x4 = x5 = x6 = x7 = x8 = 0.0
    for i in range(n - 1, -1, -1):
        lb = LbT[i]
        s = x[i] * lb[0]
        if bw >= 8:
            s -= lb[8] * x8
        if bw >= 7:
            s -= lb[7] * x7
        if bw >= 6:
            s -= lb[6] * x6
        if bw >= 5:
            s -= lb[5] * x5
        if bw >= 4:
            s -= lb[4] * x4
        if bw >= 3:
            s -= lb[3] * x3
        if bw >= 2:
            s -= lb[2] * x2
        s -= lb[1] * x1
        x[i] = s
        x8 = x7
        x7 = x6
        x6 = x5
        x5 = x4
        x4 = x3
        x3 = x2
        x2 = x1
        x1 = s


#: the most memory [bytes] element_columns spends on keeping its first pass's unit solves for
#: its second (a window's or a short route's model: a third of its cost saved)
KEEP_COLUMNS = 64 * 2**20


def element_columns(L, elem_dofs, tol=1e-15, chunk=256, keep_bytes=KEEP_COLUMNS):
    """Influence columns K^-1 e_k of each element's 4 DOFs, kept on a window of width W.

    The columns of the effective stiffness decay geometrically away from the load (the mass
    term a0 M dominates at small time steps). The window is the narrowest, centred on the
    element's DOFs, that leaves out nothing above ``tol`` of each column's peak, so the
    truncation is exact to round-off. The unit loads are solved in batches of ``chunk``
    (LAPACK), twice: once for the extent of every column, once for the windows (once only
    where the first pass's solves fit in ``keep_bytes``).

    Parameters
    ----------
    L : ndarray (bw + 1, n)  factor of :func:`cholesky`
    elem_dofs : ndarray (n_el, 4) of int
    tol : float  [-]
    chunk : int  unit loads solved at once
    keep_bytes : int  [bytes]  the most memory kept for the first pass's solves

    Returns
    -------
    cols : ndarray (n_el, 4, W)
    lo : ndarray (n_el,) of int  first DOF of each element's window
    """
    n = L.shape[1]
    elem_dofs = np.asarray(elem_dofs, np.int64)
    dofs = np.unique(elem_dofs)
    first = np.empty(n, np.int64)
    last = np.empty(n, np.int64)

    def columns(js):
        b = np.zeros((n, len(js)))
        b[js, np.arange(len(js))] = 1.0
        return solve(L, b)

    # the first pass's solves are kept for the second where they fit in keep_bytes
    keep = n * len(dofs) * 8 <= keep_bytes
    kept = []
    for i in range(0, len(dofs), chunk):
        js = dofs[i : i + chunk]
        x = columns(js)
        if keep:
            kept.append(x)
        x = np.abs(x)
        big = x >= tol * x.max(axis=0)
        first[js] = np.argmax(big, axis=0)
        last[js] = n - 1 - np.argmax(big[::-1], axis=0)
    dmin, dmax = elem_dofs.min(axis=1), elem_dofs.max(axis=1)
    span = int(np.max(dmax - dmin))
    need = np.maximum(dmin - first[elem_dofs].min(axis=1), last[elem_dofs].max(axis=1) - (dmin + span))
    H = int(max(need.max(), 0))
    W = min(n, span + 2 * H + 1)
    lo = np.clip(dmin - H, 0, n - W)
    cols = np.empty((len(elem_dofs), 4, W))
    pos = np.searchsorted(dofs, elem_dofs)  # each (element, k) slot's column among dofs
    rows = lo[:, None] + np.arange(W)  # (n_el, W): the rows of each element's window
    for i in range(0, len(dofs), chunk):
        x = kept[i // chunk] if keep else columns(dofs[i : i + chunk])
        e, k = np.nonzero((pos >= i) & (pos < i + chunk))  # the slots whose columns these are
        cols[e, k] = x[rows[e], (pos[e, k] - i)[:, None]]
    return cols, lo


@njit
def band_solves(kb, cb, mb, s_values, rhs, out_dofs, out, bad):
    """u[out_dofs] of (K + s C + s^2 M) u = rhs for each complex s, every column of rhs.

    Banded Gauss elimination without pivoting (the matrix is complex symmetric and, for the
    damped track, diagonally strong); a pivot below 1e-13 of the largest diagonal entry flags
    the frequency in ``bad`` for a solve with pivoting. Full-band storage: entry (i, j) is
    kb[bw + i - j, j], as scipy.linalg.solve_banded takes it.
    """
    nb, n = kb.shape
    bw = (nb - 1) // 2
    m = rhs.shape[1]
    a = np.empty((nb, n), dtype=np.complex128)
    b = np.empty((n, m), dtype=np.complex128)
    for q in range(len(s_values)):
        s = s_values[q]
        for r in range(nb):
            for c in range(n):
                a[r, c] = kb[r, c] + s * cb[r, c] + s * s * mb[r, c]
        for i in range(n):
            for c in range(m):
                b[i, c] = rhs[i, c]
        scale = 0.0
        for c in range(n):
            scale = max(scale, abs(a[bw, c]))
        ok = True
        for k in range(n):
            piv = a[bw, k]
            if abs(piv) < 1e-13 * scale:
                ok = False
                break
            imax = min(n - 1, k + bw)
            for i in range(k + 1, imax + 1):
                l = a[bw + i - k, k] / piv
                if l == 0:
                    continue
                for jj in range(k + 1, imax + 1):
                    a[bw + i - jj, jj] -= l * a[bw + k - jj, jj]
                for c in range(m):
                    b[i, c] -= l * b[k, c]
        if not ok:
            bad[q] = True
            continue
        for i in range(n - 1, -1, -1):
            jmax = min(n - 1, i + bw)
            for c in range(m):
                acc = b[i, c]
                for jj in range(i + 1, jmax + 1):
                    acc -= a[bw + i - jj, jj] * b[jj, c]
                b[i, c] = acc / a[bw, i]
        for d in range(len(out_dofs)):
            for c in range(m):
                out[q, d, c] = b[out_dofs[d], c]


def harmonic_response(kb, cb, mb, omegas, rhs, j):
    """Displacement of DOF j under the harmonic load vector rhs, for each omega [m/N].

    Parameters
    ----------
    kb, cb, mb : ndarray (2 bw + 1, n)  full-band K, C, M
    omegas : ndarray  [rad/s]
    rhs : ndarray (n,)  load amplitudes [N]
    j : int
    """
    omegas = np.ascontiguousarray(omegas, dtype=float)
    res = np.zeros((len(omegas), 1, 1), complex)
    bad = np.zeros(len(omegas), bool)
    band_solves(
        kb, cb, mb, 1j * omegas, np.asarray(rhs, complex).reshape(-1, 1), np.array([int(j)]), res, bad
    )
    out = res[:, 0, 0]
    bw = (kb.shape[0] - 1) // 2
    if bad.any():
        import scipy.linalg
    for q in np.flatnonzero(bad):
        w = omegas[q]
        out[q] = scipy.linalg.solve_banded((bw, bw), kb + 1j * w * cb - w * w * mb, np.asarray(rhs, complex))[
            j
        ]
    return out


#: most lanes the lanes kernels solve at once (and so the time loop integrates): a row of their
#: work buffer holds LANE_WIDTH displacements, then their changes over the last step, then
#: LANE_WIDTH right-hand sides, which the solve overwrites with its results
LANE_WIDTH = 16
_LANES_ROW = 3 * LANE_WIDTH
# the buffer's offsets as unsigned constants (the lanes kernels): rows 1..8 apart, and its parts
_U = np.uint64
_O1, _O2, _O3, _O4, _O5, _O6, _O7, _O8 = (_U(k * _LANES_ROW) for k in range(1, 9))
_D_PART = _U(LANE_WIDTH)
_X_PART = _U(2 * LANE_WIDTH)
#: the buffer's column of lane 0's right-hand side (an int, for slicing: the time loop adds the
#: loads of the wheels and voids there)
X_COLUMN = 2 * LANE_WIDTH


#: the alignment [bytes] of the arrays whose rows the lanes run through: a cache line, and an
#: AVX-512 vector, so that no vector of a row straddles two lines (numpy aligns to 16 bytes;
#: 16 lanes of a ballast window, 22.7 ms a chunk aligned against 24-38 ms at the offsets
#: numpy gives, same process)
ALIGNMENT = 64


def aligned_zeros(shape) -> np.ndarray:
    """A C-contiguous float array of zeros whose first element is ALIGNMENT-aligned.

    Parameters
    ----------
    shape : tuple of int

    Examples
    --------
    >>> aligned_zeros((3, 16)).ctypes.data % ALIGNMENT
    0
    """
    size = int(np.prod(shape))
    raw = np.zeros(size + ALIGNMENT // 8)
    k = (-raw.ctypes.data % ALIGNMENT) // 8  # numpy's float arrays are 8-byte aligned at least
    return raw[k : k + size].reshape(shape)


def aligned_copy(a) -> np.ndarray:
    """An ALIGNMENT-aligned copy of a float array (:func:`aligned_zeros`)."""
    b = aligned_zeros(np.shape(a))
    b[...] = a
    return b


#: lanes a vector register holds (AVX-512: 8 doubles)
VECTOR_LANES = 8


@njit
def _vectors(lanes):
    """The lanes rounded up to whole vectors (at most LANE_WIDTH), unsigned: the buffer's loops
    that only read and write the buffer run over these, so that no lane runs in LLVM's scalar
    remainder (10 lanes: 16 in two vectors, not 8 in one and 2 one by one). The extra lanes
    hold zeros and stay so: their sums and solves are of zeros."""
    return _U(min((lanes + VECTOR_LANES - 1) // VECTOR_LANES * VECTOR_LANES, LANE_WIDTH))


def lanes_buffer(n: int, lanes: int) -> np.ndarray:
    """The work buffer of :func:`free_load_lanes` and :func:`free_solve_lanes` for n DOFs
    (zeros, aligned: its padding rows stay zeros)."""
    if lanes > LANE_WIDTH:
        raise ValueError(f"lanes = {lanes} is not allowed; at most LANE_WIDTH = {LANE_WIDTH} at once")
    return aligned_zeros((n + 2 * PAD, _LANES_ROW)) if lanes > 1 else np.zeros((1, 1))


@njit
def free_load_lanes(ctag, Cr, U, Up, B):  # noqa: C901 - the terms of every bandwidth
    """Load the lanes buffer ``B`` for :func:`free_solve_lanes`: the displacements ``U``, their
    changes ``U - Up`` and the damping part of the free step's right-hand side,
    ``(4 / dt) C (u - u_prev)`` (its rows in place of the right-hand sides).

    ``len(ctag)`` is the bandwidth of C (a tuple: the terms beyond it are compiled out), ``Cr``
    (n, 2 len(ctag) + 1) the rows of (4 / dt) C in band storage (:func:`band_rows`; the
    product with 4 / dt made once), ``U`` and ``Up`` (n + 2 PAD, L) padded with PAD rows of
    zeros on either side, L <= LANE_WIDTH. Each row's sum runs over its columns in ascending
    order from an exact zero, as the scatter of C's entries in coordinate form (sorted by row,
    then column: the canonical sparse form) into a zeroed right-hand side adds them: the
    absent entries of the band add exact zeros, so every lane's value is bit-identical to
    the scatter's. The lanes run through ``B``, whose terms are at distances known when
    compiling (see :func:`free_solve_lanes`).
    """
    cw = len(ctag)
    n = Cr.shape[0]
    nb = _U(U.shape[1])
    nv = _vectors(U.shape[1])
    Bf = B.reshape(B.size)
    for i in range(n):
        q0 = _U((PAD + i) * _LANES_ROW)
        ur, upr = U[PAD + i], Up[PAD + i]
        for lane in range(nb):
            u = ur[lane]
            Bf[q0 + lane] = u
            Bf[q0 + _D_PART + lane] = u - upr[lane]
    for i in range(n):
        q0 = _U((PAD + i) * _LANES_ROW) + _D_PART
        cr = Cr[i]
        c0 = cr[cw]
        cm1 = cp1 = cm2 = cp2 = cm3 = cp3 = cm4 = cp4 = cm5 = cp5 = cm6 = cp6 = cm7 = cp7 = cm8 = cp8 = 0.0
        if cw >= 1:
            cm1, cp1 = cr[cw - 1], cr[cw + 1]
        if cw >= 2:
            cm2, cp2 = cr[cw - 2], cr[cw + 2]
        if cw >= 3:
            cm3, cp3 = cr[cw - 3], cr[cw + 3]
        if cw >= 4:
            cm4, cp4 = cr[cw - 4], cr[cw + 4]
        if cw >= 5:
            cm5, cp5 = cr[cw - 5], cr[cw + 5]
        if cw >= 6:
            cm6, cp6 = cr[cw - 6], cr[cw + 6]
        if cw >= 7:
            cm7, cp7 = cr[cw - 7], cr[cw + 7]
        if cw >= 8:
            cm8, cp8 = cr[cw - 8], cr[cw + 8]
        for lane in range(nv):
            q = q0 + lane
            s = 0.0
            if cw >= 8:
                s += cm8 * Bf[q - _O8]
            if cw >= 7:
                s += cm7 * Bf[q - _O7]
            if cw >= 6:
                s += cm6 * Bf[q - _O6]
            if cw >= 5:
                s += cm5 * Bf[q - _O5]
            if cw >= 4:
                s += cm4 * Bf[q - _O4]
            if cw >= 3:
                s += cm3 * Bf[q - _O3]
            if cw >= 2:
                s += cm2 * Bf[q - _O2]
            if cw >= 1:
                s += cm1 * Bf[q - _O1]
            s += c0 * Bf[q]
            if cw >= 1:
                s += cp1 * Bf[q + _O1]
            if cw >= 2:
                s += cp2 * Bf[q + _O2]
            if cw >= 3:
                s += cp3 * Bf[q + _O3]
            if cw >= 4:
                s += cp4 * Bf[q + _O4]
            if cw >= 5:
                s += cp5 * Bf[q + _O5]
            if cw >= 6:
                s += cp6 * Bf[q + _O6]
            if cw >= 7:
                s += cp7 * Bf[q + _O7]
            if cw >= 8:
                s += cp8 * Bf[q + _O8]
            Bf[q + _D_PART] = s


@njit
def free_solve_lanes(tag, Kr, LfT, LbT, Up, Un, B):  # noqa: C901 - the terms of every bandwidth
    """:func:`free_step` for several right-hand sides at once, the lanes innermost, and the
    free displacements from it: ``Un = 2 U - Up - x``, x = K_eff^-1 (4 K u + rex).

    ``len(tag)`` is the bandwidth (a tuple: the terms below beyond it are compiled out).
    ``B`` is the work buffer (:func:`lanes_buffer`) as :func:`free_load_lanes` filled it,
    with the other loads of the right-hand side rex added to its rows; ``Up`` and ``Un``
    (n + 2 PAD, L) padded with PAD rows of zeros on either side, L <= LANE_WIDTH: lane l of
    every array is one independent system (a realisation). Each lane's row is one expression
    of the operations free_step makes, in the same order (a term with a zero of the padding
    subtracts an exact zero), and so is ``Un``'s of the time loop's, so every lane's result
    is bit-identical to that of free_step and the loop on that lane alone.

    The lanes run through ``B``, whose row holds their displacements, their changes and
    right-hand sides (then results) side by side: every term of a row is then one array at a distance known
    when compiling, and the indices are unsigned (no test for negative ones), so the loop
    over the lanes vectorises without a test per row of whether the arrays overlap (LLVM's,
    which cost more than the row's arithmetic: 16 lanes of a 583-DOF window, 40 against 8 us
    a solve, same process, interleaved).
    """
    bw = len(tag)
    n = Kr.shape[0]
    nb = _U(Up.shape[1])
    nv = _vectors(Up.shape[1])
    Bf = B.reshape(B.size)
    for i in range(n):
        q0 = _U((PAD + i) * _LANES_ROW)
        kr, lf = Kr[i], LfT[i]
        k0, km1, kp1, l0, l1 = kr[bw], kr[bw - 1], kr[bw + 1], lf[0], lf[1]
        km2 = kp2 = km3 = kp3 = km4 = kp4 = km5 = kp5 = km6 = kp6 = km7 = kp7 = km8 = kp8 = 0.0
        l2 = l3 = l4 = l5 = l6 = l7 = l8 = 0.0
        if bw >= 2:
            km2, kp2, l2 = kr[bw - 2], kr[bw + 2], lf[2]
        if bw >= 3:
            km3, kp3, l3 = kr[bw - 3], kr[bw + 3], lf[3]
        if bw >= 4:
            km4, kp4, l4 = kr[bw - 4], kr[bw + 4], lf[4]
        if bw >= 5:
            km5, kp5, l5 = kr[bw - 5], kr[bw + 5], lf[5]
        if bw >= 6:
            km6, kp6, l6 = kr[bw - 6], kr[bw + 6], lf[6]
        if bw >= 7:
            km7, kp7, l7 = kr[bw - 7], kr[bw + 7], lf[7]
        if bw >= 8:
            km8, kp8, l8 = kr[bw - 8], kr[bw + 8], lf[8]
        for lane in range(nv):
            q = q0 + lane
            a = k0 * Bf[q]
            if bw >= 8:
                a += km8 * Bf[q - _O8] + kp8 * Bf[q + _O8]
            if bw >= 7:
                a += km7 * Bf[q - _O7] + kp7 * Bf[q + _O7]
            if bw >= 6:
                a += km6 * Bf[q - _O6] + kp6 * Bf[q + _O6]
            if bw >= 5:
                a += km5 * Bf[q - _O5] + kp5 * Bf[q + _O5]
            if bw >= 4:
                a += km4 * Bf[q - _O4] + kp4 * Bf[q + _O4]
            if bw >= 3:
                a += km3 * Bf[q - _O3] + kp3 * Bf[q + _O3]
            if bw >= 2:
                a += km2 * Bf[q - _O2] + kp2 * Bf[q + _O2]
            a += km1 * Bf[q - _O1] + kp1 * Bf[q + _O1]
            v = (4.0 * a + Bf[q + _X_PART]) * l0
            qx = q + _X_PART
            if bw >= 8:
                v -= l8 * Bf[qx - _O8]
            if bw >= 7:
                v -= l7 * Bf[qx - _O7]
            if bw >= 6:
                v -= l6 * Bf[qx - _O6]
            if bw >= 5:
                v -= l5 * Bf[qx - _O5]
            if bw >= 4:
                v -= l4 * Bf[qx - _O4]
            if bw >= 3:
                v -= l3 * Bf[qx - _O3]
            if bw >= 2:
                v -= l2 * Bf[qx - _O2]
            v -= l1 * Bf[qx - _O1]
            Bf[qx] = v
    for i in range(n - 1, -1, -1):
        q0 = _U((PAD + i) * _LANES_ROW) + _X_PART
        lb = LbT[i]
        b0, b1 = lb[0], lb[1]
        b2 = b3 = b4 = b5 = b6 = b7 = b8 = 0.0
        if bw >= 2:
            b2 = lb[2]
        if bw >= 3:
            b3 = lb[3]
        if bw >= 4:
            b4 = lb[4]
        if bw >= 5:
            b5 = lb[5]
        if bw >= 6:
            b6 = lb[6]
        if bw >= 7:
            b7 = lb[7]
        if bw >= 8:
            b8 = lb[8]
        for lane in range(nv):
            q = q0 + lane
            v = Bf[q] * b0
            if bw >= 8:
                v -= b8 * Bf[q + _O8]
            if bw >= 7:
                v -= b7 * Bf[q + _O7]
            if bw >= 6:
                v -= b6 * Bf[q + _O6]
            if bw >= 5:
                v -= b5 * Bf[q + _O5]
            if bw >= 4:
                v -= b4 * Bf[q + _O4]
            if bw >= 3:
                v -= b3 * Bf[q + _O3]
            if bw >= 2:
                v -= b2 * Bf[q + _O2]
            v -= b1 * Bf[q + _O1]
            Bf[q] = v
    for i in range(n):
        q0 = _U((PAD + i) * _LANES_ROW)
        upr, unr = Up[PAD + i], Un[PAD + i]
        for lane in range(nb):
            unr[lane] = 2.0 * Bf[q0 + lane] - upr[lane] - Bf[q0 + _X_PART + lane]
