"""Track finite element model against closed forms, convergence and reference solvers."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg

import railbook as rb
from railbook import beam
from railbook.layout import sleeper_positions, zhai_ballast_mass
from railbook.track import assemble, to_banded
from railbook.workbook import paper
from railbook.workbook.validation import timoshenko_winkler_deflection

RAIL = rb.load_track("ballast").rail


def test_pinned_pinned_analytic_values():
    # docs/model.md: about 1067 Hz at 0.60 m and 939 Hz at 0.65 m
    assert paper.pinned_pinned_frequency("ballast") == pytest.approx(1067, abs=1)
    assert paper.pinned_pinned_frequency("rheda2000") == pytest.approx(939, abs=1)


@pytest.mark.parametrize("span", [0.60, 0.65])
def test_pinned_pinned_frequency_of_point_supported_rail(span):
    # a rail over 10 rigid point supports: the lowest mode is the pinned-pinned mode
    n_spans, epb = 10, 8
    x = np.linspace(0, n_spans * span, n_spans * epb + 1)
    n = 2 * len(x)
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    E, I, k, G, A, rho = (
        RAIL.youngs_modulus,
        RAIL.second_moment,
        RAIL.shear_coefficient,
        RAIL.shear_modulus,
        RAIL.area,
        RAIL.density,
    )
    for e in range(len(x) - 1):
        L = x[e + 1] - x[e]
        d = slice(2 * e, 2 * e + 4)
        K[d, d] += beam.stiffness(E, I, k, G, A, L)
        M[d, d] += beam.mass(rho, A, I, L, beam.shear_parameter(E, I, k, G, A, L))
    pinned = 2 * np.arange(0, len(x), epb)
    free = np.setdiff1d(np.arange(n), pinned)
    w2 = scipy.linalg.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    f_fe = np.sqrt(w2[0]) / (2 * np.pi)
    f_an = paper.timoshenko_simply_supported(E, I, k, G, A, rho, span)
    assert f_fe == pytest.approx(f_an, rel=5e-3)  # issue: < 0.5 %


def test_track_receptance_peak_converges_to_pinned_pinned():
    f_an = paper.pinned_pinned_frequency("ballast")
    epbs = np.array([2, 4, 8])
    err = []
    for epb in epbs:
        peaks = rb.track_modes("ballast", "midspan", fmin=900, fmax=1300, n=1500, elements_per_bay=int(epb))
        err.append(abs(peaks[np.argmin(abs(peaks - f_an))] - f_an) / f_an)
    rate = -np.polyfit(np.log(epbs), np.log(err), 1)[0]
    assert rate > 1.8  # at least second order in the element length
    assert err[-1] < 5e-3  # the default mesh (8 per bay) is within 0.5 %


def _winkler_track(k_foundation, spacing=0.1, kappa=None):
    trk = rb.load_track("ballast")
    rail = trk.rail if kappa is None else dataclasses.replace(trk.rail, shear_coefficient=kappa)
    return dataclasses.replace(
        trk,
        name="winkler",
        length=60.0,
        sleeper_spacing=spacing,
        pad_stiffness=1e13,
        ballast_stiffness=k_foundation * spacing,
        rail=rail,
    )


def _static_centre_deflection(trk, F):
    tm = assemble(trk, 2)
    f = np.zeros(tm.n_dof)
    j = tm.rail_w_dof(0.0)
    f[j] = F
    return scipy.sparse.linalg.spsolve(tm.K.tocsc(), f)[j]


def test_static_deflection_winkler_euler():
    # soft bed, kappa = 1: shear adds E I beta^2 / (kappa G A) ~ 0.3 % of flexibility and the
    # 0.1 m supports (beta s = 0.08) smear the bed by less: 1 % tolerance covers both
    k, F = 1e7, 100e3
    trk = _winkler_track(k, kappa=1.0)
    beta = (k / (4 * RAIL.youngs_modulus * RAIL.second_moment)) ** 0.25
    w = _static_centre_deflection(trk, F)
    assert w == pytest.approx(F * beta / (2 * k), rel=1e-2)


def test_static_deflection_winkler_timoshenko():
    # a realistic bed (100 kN/mm per 0.6 m) where shear adds ~6 %: against the Timoshenko
    # closed form; what is left is the discreteness of the 0.1 m supports (< 0.5 %)
    k, F = 100e6 / 0.6, 100e3
    trk = _winkler_track(k)
    w = _static_centre_deflection(trk, F)
    beta = (k / (4 * RAIL.youngs_modulus * RAIL.second_moment)) ** 0.25
    assert w == pytest.approx(timoshenko_winkler_deflection(trk.rail, k, F), rel=5e-3)
    assert w / (F * beta / (2 * k)) > 1.03  # the shear flexibility is really there


@pytest.mark.parametrize("name", ["ballast", "ballast_zhai", "rheda2000", "aftrav"])
def test_static_force_balance(name):
    """A static load is carried entirely by the pads and by the ground (to round-off)."""
    tm = assemble(name, 2)
    trk = tm.track
    F = 100e3
    f = np.zeros(tm.n_dof)
    f[tm.rail_w_dof(0.65 * 3 if trk.is_slab else 0.6 * 3)] = F
    u = scipy.sparse.linalg.spsolve(tm.K.tocsc(), f)
    pads = trk.pad_stiffness * (u[tm.pad_rail_dof] - u[tm.pad_support_dof])
    assert pads.sum() == pytest.approx(F, rel=1e-9)
    # ground reactions: the springs to ground (ballast k_b, or the foundation k_c below the
    # lower support DOF) carry the same load
    lower = trk.topology in ("ballast_series_foundation", "ballast_mass")
    ground = tm.pad_support_dof + (1 if lower else 0)
    k_ground = trk.ballast_stiffness if trk.topology == "sleeper_on_ballast" else trk.foundation_stiffness
    assert (k_ground * u[ground]).sum() == pytest.approx(F, rel=1e-9)


def test_receptance_matches_scipy_banded_solver():
    tm = assemble("rheda2000", 4)
    f = np.array([10.0, 164.0, 600.0, 940.0, 2500.0])
    r = rb.receptance(tm, f, "midspan")
    bw = tm.bandwidth
    kb, cb, mb = (to_banded(A, bw) for A in (tm.K, tm.C, tm.M))
    j = tm.rail_w_dof(0.325)
    for fi, ri in zip(f, r.values):
        w = 2 * np.pi * fi
        b = np.zeros(tm.n_dof, complex)
        b[j] = 1
        ref = scipy.linalg.solve_banded((bw, bw), kb + 1j * w * cb - w * w * mb, b)[j]
        assert ri == pytest.approx(ref, rel=1e-10)
    assert r.attrs["units"] == "m/N" and r.frequency.attrs["units"] == "Hz"


def test_receptance_low_frequency_is_static_flexibility():
    tm = assemble("ballast", 4)
    j = tm.rail_w_dof(0.0)
    f = np.zeros(tm.n_dof)
    f[j] = 1.0
    static = scipy.sparse.linalg.spsolve(tm.K.tocsc(), f)[j]
    assert rb.receptance(tm, [0.0], "sleeper").values[0].real == pytest.approx(static, rel=1e-10)


def test_ballast_modes_close_to_table3():
    peaks = rb.track_modes("ballast", "midspan")
    assert peaks[0] == pytest.approx(110, rel=0.03)
    assert peaks[1] == pytest.approx(288, rel=0.03)


def test_sleepers_centred_and_aftrav_overhangs_equal():
    for name in ("ballast", "rheda2000", "aftrav"):
        trk = rb.load_track(name)
        xs = sleeper_positions(trk)
        assert 0.0 in xs
        assert xs[0] == pytest.approx(-xs[-1])
        tm = assemble(trk, 2)
        assert tm.x_nodes[0] == pytest.approx(-trk.length / 2) and tm.x_nodes[-1] == pytest.approx(
            trk.length / 2
        )
    trk = rb.load_track("aftrav")
    assert len(sleeper_positions(trk)) == 143  # 142 bays of 0.65 m, 0.625 m overhang each side


def test_zhai_ballast_mass():
    trk = rb.load_track("ballast_zhai")
    t = np.tan(np.radians(35.0))
    h, le, lb = 0.40, 0.95, 0.273
    vol = h * (le * lb + (le + lb) * h * t + 4 / 3 * h * h * t * t)
    assert zhai_ballast_mass(trk) == pytest.approx(1800 * vol)
    assert 400 < zhai_ballast_mass(trk) < 700


def test_matrices_are_sparse_banded_symmetric():
    for name in rb.list_tracks():
        tm = assemble(name)
        assert tm.bandwidth <= 6
        for A in (tm.M, tm.C, tm.K):
            assert abs(A - A.T).max() <= 1e-9 * abs(A).max()
            assert A.nnz < 20 * tm.n_dof


def test_bad_inputs():
    with pytest.raises(ValueError, match="position = 'centre' is not allowed"):
        rb.receptance("ballast", [100.0], position="centre")
    with pytest.raises(ValueError, match="elements_per_bay = 3 is not allowed"):
        assemble("ballast", 3)
    with pytest.raises(ValueError, match="frequency = .* is not allowed"):
        rb.receptance("ballast", [-1.0])


# --- rail theories, railpad mass, rail joints (railbook 0.2) -----------------------------
def _euler(track):
    return dataclasses.replace(
        track, name=f"{track.name}_eb", rail=dataclasses.replace(track.rail, theory="euler_bernoulli")
    )


def test_euler_bernoulli_pinned_pinned_frequency():
    """Euler-Bernoulli pinned-pinned frequency of a 0.60 m span, (pi/L)^2 sqrt(EI/rho A) / 2 pi,
    against the receptance peak at mid-span (8 elements per bay): < 0.5 % (issue)."""
    trk = _euler(rb.load_track("ballast"))
    r = trk.rail
    f_an = (
        (np.pi / trk.sleeper_spacing) ** 2
        * np.sqrt(r.youngs_modulus * r.second_moment / (r.density * r.area))
        / (2 * np.pi)
    )
    peak = rb.track_modes(trk, "midspan", fmin=1000.0, fmax=2000.0, n=4000).max()
    assert peak == pytest.approx(f_an, rel=5e-3)


def test_euler_bernoulli_winkler_static_deflection():
    """A densely supported rail (0.1 m) is a beam on a Winkler bed: w = F beta / (2 k),
    beta = (k / 4 E I)^(1/4) (Hetenyi 1946); < 0.5 % (issue), from the receptance at 0 Hz."""
    k = 1e7  # [N/m^2]
    trk = _euler(
        dataclasses.replace(
            rb.load_track("ballast"),
            name="winkler",
            sleeper_spacing=0.1,
            pad_stiffness=1e13,
            pad_damping=0.0,
            sleeper_mass=1e-3,
            ballast_stiffness=k * 0.1,
            ballast_damping=0.0,
        )
    )
    E, I = trk.rail.youngs_modulus, trk.rail.second_moment
    beta = (k / (4 * E * I)) ** 0.25
    w = abs(rb.receptance(trk, [0.0], "sleeper", elements_per_bay=2).values[0])
    assert w == pytest.approx(beta / (2 * k), rel=5e-3)


def test_timoshenko_tends_to_euler_bernoulli_as_shear_stiffness_grows():
    """The shear stiffness kappa G A grows without bound as Poisson's ratio -> -1
    (G = E / 2(1 + nu)). The Timoshenko pinned-pinned frequency then tends to that of a
    beam without shear flexibility but with rotary inertia (Rayleigh: w^2 = E I k^4 /
    (rho A + rho I k^2), k = pi / L), the gap shrinking with the shear flexibility; what is
    left, the rotary inertia, is the rest of the difference to Euler-Bernoulli, which drops
    both (FE Euler-Bernoulli = its closed form to 0.5 %)."""
    trk = rb.load_track("ballast")
    r = trk.rail
    k = np.pi / trk.sleeper_spacing
    E, I, A, rho = r.youngs_modulus, r.second_moment, r.area, r.density
    f_rayleigh = np.sqrt(E * I * k**4 / (rho * A + rho * I * k**2)) / (2 * np.pi)
    f_eb = np.sqrt(E * I * k**4 / (rho * A)) / (2 * np.pi)
    gaps = []
    for nu in (0.3, -0.9, -0.99, -0.999):
        stiff = dataclasses.replace(trk, name=f"nu{nu}", rail=dataclasses.replace(r, poisson_ratio=nu))
        gaps.append(f_rayleigh - rb.track_modes(stiff, "midspan", fmin=900.0, fmax=2000.0, n=3000).max())
    assert gaps == sorted(gaps, reverse=True) and gaps[0] > 0.2 * f_rayleigh
    assert abs(gaps[-1]) < 0.005 * f_rayleigh  # no shear flexibility left: Rayleigh's beam
    f_fe = rb.track_modes(_euler(trk), "midspan", fmin=900.0, fmax=2000.0, n=3000).max()
    assert f_fe == pytest.approx(f_eb, rel=5e-3)


def test_railpad_mass_is_split_between_rail_and_support():
    trk = rb.load_track("ballast")
    with_pads = dataclasses.replace(trk, name="pads", pad_mass=4.0)
    a, b = assemble(trk, 2), assemble(with_pads, 2)
    n_pads = len(a.pad_rail_dof)
    ones = np.ones(a.n_dof)
    added = (b.M - a.M) @ ones
    # no rigid-body check of the rotations needed: the mass added is on translations only
    assert added[a.pad_rail_dof] == pytest.approx(np.full(n_pads, 2.0))
    assert added[a.pad_support_dof] == pytest.approx(np.full(n_pads, 2.0))
    assert added.sum() == pytest.approx(4.0 * n_pads)
    assert rb.track_modes(with_pads)[0] < rb.track_modes(trk)[0]  # heavier: lower


def test_rail_joint_from_pinned_to_continuous():
    """A joint is a hinge of rotational stiffness k_theta at a node. Fully continuous
    (k = inf) is the plain rail; a stiff hinge tends to it; a pinned hinge in a rail on a
    Winkler bed doubles the static deflection under a load at the hinge (two semi-infinite
    beams, each carrying F/2 at its free end: w = 2 (F/2) beta / k; Hetenyi 1946)."""
    from railbook.parameters import RailJoint

    trk = rb.load_track("ballast")
    plain = rb.receptance(trk, [0.0, 150.0], "midspan").values
    cont = dataclasses.replace(trk, name="j_inf", joints=(RailJoint(0.3, float("inf")),))
    assert np.array_equal(rb.receptance(cont, [0.0, 150.0], "midspan").values, plain)
    stiff = dataclasses.replace(trk, name="j_stiff", joints=(RailJoint(0.3, 1e12),))
    assert rb.receptance(stiff, [0.0, 150.0], "midspan").values == pytest.approx(plain, rel=1e-4)
    k = 1e7
    bed = dict(
        sleeper_spacing=0.1,
        pad_stiffness=1e13,
        pad_damping=0.0,
        sleeper_mass=1e-3,
        ballast_stiffness=k * 0.1,
        ballast_damping=0.0,
    )
    w = [
        abs(
            rb.receptance(
                _euler(dataclasses.replace(trk, name=f"w{i}", joints=j, **bed)),
                [0.0],
                "sleeper",
                elements_per_bay=2,
            ).values[0]
        )
        for i, j in enumerate(((), (RailJoint(0.0, 0.0),)))
    ]
    assert w[1] / w[0] == pytest.approx(2.0, rel=5e-3)


def test_pinned_pinned_frequency_follows_the_rail_theory():
    """railbook 0.2 returned Timoshenko's 1067 Hz whatever the theory; the Euler-Bernoulli
    closed form (pi / s)^2 sqrt(E I / rho A) / 2 pi is 1420.4 Hz at 0.60 m."""
    trk = _euler(rb.load_track("ballast"))
    assert paper.pinned_pinned_frequency(trk) == pytest.approx(1420.4, abs=0.05)
    assert paper.pinned_pinned_frequency("ballast") == pytest.approx(1067.3, abs=0.05)


@pytest.mark.parametrize(
    "name, timoshenko, euler",
    [("ballast", (1.597, 2.145), (1.661, 2.244)), ("rheda2000", (1.546, 2.028), (1.591, 2.091))],
)
def test_pinned_hinge_factor_on_discrete_tracks(name, timoshenko, euler):
    """On a continuous (Winkler) bed a pinned hinge doubles the static deflection under the
    load at the hinge; on the bundled discretely supported tracks the factor is below 2 with
    the joint over a sleeper and above 2 with it suspended mid-span (docs/model.md states
    these values; 3 decimals)."""
    from railbook.parameters import RailJoint

    for trk, expected in ((rb.load_track(name), timoshenko), (_euler(rb.load_track(name)), euler)):
        s = trk.sleeper_spacing
        for (pos, where), factor in zip(((0.0, "sleeper"), (0.5 * s, "midspan")), expected):
            plain = abs(rb.receptance(trk, [0.0], where).values[0])
            hinged = dataclasses.replace(trk, name=f"{trk.name}_h_{where}", joints=(RailJoint(pos, 0.0),))
            assert abs(rb.receptance(hinged, [0.0], where).values[0]) / plain == pytest.approx(
                factor, abs=5e-4
            )


@pytest.mark.parametrize("name", ["ballast", "rheda2000"])
def test_element_columns_are_the_effective_stiffness_solves_truncated_at_round_off(name):
    # railbook.banded.element_columns: K_eff^-1 e_k of each element's 4 DOFs on a window of
    # width W, each column whole wherever it exceeds 1e-15 of its peak; the same columns
    # whether the first pass's solves are kept or solved again, in any batch size
    from railbook import banded, integration

    tm = assemble(name, 2)
    c = integration.newmark_constants(5e-5)
    L = banded.cholesky(tm.K + c[1] * tm.C + c[0] * tm.M, tm.bandwidth)
    cols, lo = banded.element_columns(L, tm.elem_dofs)
    n, W = tm.n_dof, cols.shape[2]
    assert cols.shape == (len(tm.elem_dofs), 4, W) and W < n // 4  # a window, not the whole model
    exact = scipy.linalg.cho_solve_banded((L, True), np.eye(n), check_finite=False)
    for e in range(0, len(tm.elem_dofs), 7):
        for k, j in enumerate(tm.elem_dofs[e]):
            full = exact[:, j]
            inside = np.zeros(n, bool)
            inside[lo[e] : lo[e] + W] = True
            np.testing.assert_allclose(cols[e, k], full[inside], rtol=1e-12, atol=1e-12 * np.abs(full).max())
            assert np.abs(full[~inside]).max(initial=0.0) < 1e-15 * np.abs(full).max()
    for chunk in (256, 37):
        again = banded.element_columns(L, tm.elem_dofs, chunk=chunk, keep_bytes=0)
        np.testing.assert_array_equal(again[0], cols)
        np.testing.assert_array_equal(again[1], lo)
