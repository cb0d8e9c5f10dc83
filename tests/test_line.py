"""The track along its length: lines of segments, varying supports, hanging sleepers.

Verification (issue: the track along its length): ROSE's varying-foundation benchmark through
railbook's own API against the closed form far from the step and against an exact solution
of the stepped Winkler beam across it; each segment's static deflection far from the junction
equals its uniform track's; a void of zero gap is bit-identical to the intact track, a very
large one equals a missing support; the impact at a void converges with the time step.
"""

import dataclasses
import math

import numpy as np
import pytest

import railbook as rb
from railbook import integration
from railbook.line import GAP_MAX, Line

# --- the ROSE benchmark: an Euler-Bernoulli beam on a stepped Winkler foundation -------------
EI, RHO_A = 1.28e7, 120.0  # [N m^2], [kg/m]
K_SOFT, K_STIFF, SPACING = 4e5, 4e6, 0.5  # springs [N/m] every 0.5 m
LOAD, SPEED = 18e3, 36.0  # [N], [km/h] (10 m/s)


def _winkler_track(name, k_spring):
    """railbook's track of the benchmark: the rail on springs (a rigid pad, a sleeper of
    negligible mass, the spring as ballast)."""
    base = rb.load_track("ballast")
    E = 210e9
    rail = dataclasses.replace(base.rail, theory="euler_bernoulli", second_moment=EI / E, area=RHO_A / 7850.0)
    return dataclasses.replace(
        base,
        name=name,
        rail=rail,
        sleeper_spacing=SPACING,
        pad_stiffness=1e12,  # rigid: the spring is the ballast's
        pad_damping=0.0,
        sleeper_mass=1e-3,
        ballast_stiffness=k_spring,
        ballast_damping=100.0,  # a little, so that the start transient dies out
    )


def _load_vehicle():
    """A single load of LOAD: the half-axle model (a wheel mass under a constant force)."""
    veh = rb.load_vehicle("hs17t")
    mr = 100.0
    return dataclasses.replace(
        veh,
        name="benchmark_load",
        wheel_mass=mr,
        bogie_mass=1.0,
        car_body_mass=LOAD / veh.gravity - mr - 1.0,
        car_body_pitch_inertia=None,
        hertz_stiffness=None,
        hertz_reference_load=None,
    )


def _winkler_closed_form(k):
    """Far from the step: the deflection under a point load on a continuous Winkler beam,
    w = F beta / (2 k), beta = (k / 4 EI)^(1/4), k the foundation modulus [N/m^2]."""
    beta = (k / (4 * EI)) ** 0.25
    return LOAD * beta / (2 * k)


def _stepped_beam(x, a, k1, k2):
    """Static deflection [m] at x of an infinite EB beam, foundation modulus k1 for x < 0 and
    k2 for x > 0, under LOAD at a: exponential solutions in each region, matched at 0
    (w, w', w'', w''' continuous) and at a (w, w', w'' continuous, EI w''' jumps by -LOAD)."""
    b1, b2 = (k1 / (4 * EI)) ** 0.25, (k2 / (4 * EI)) ** 0.25

    def basis(b, x, decay):  # e^{-+bx} cos, e^{-+bx} sin and their derivatives 0..3
        s = -b if decay else b
        rows = []
        for fn in ("c", "s"):
            vals = []
            for n in range(4):
                # derivative of e^{s x} (cos bx | sin bx): complex form e^{(s + i b) x}
                z = (s + 1j * b) ** n * np.exp((s + 1j * b) * x)
                vals.append(z.real if fn == "c" else z.imag)
            rows.append(vals)
        return np.array(rows).T  # (4 derivatives, 2 functions)

    def four(b, x):  # all four homogeneous solutions (growing and decaying)
        return np.hstack([basis(b, x, True), basis(b, x, False)])

    # unknowns: left (2, growing as x -> -inf excluded: e^{+b1 x}), middle (4), right (2)
    left_k, right_k = (b1, b2)
    if a >= 0:  # regions: x < 0 (k1), 0 < x < a (k2), x > a (k2)
        mid_b = b2
        at_step = (basis(left_k, 0.0, False), four(mid_b, 0.0))
        at_load = (four(mid_b, a), basis(right_k, a, True))
    else:  # x < a (k1), a < x < 0 (k1), x > 0 (k2)
        mid_b = b1
        at_load = (basis(left_k, a, False), four(mid_b, a))
        at_step = (four(mid_b, 0.0), basis(right_k, 0.0, True))
    A = np.zeros((8, 8))
    rhs = np.zeros(8)
    if a >= 0:
        A[0:4, 0:2], A[0:4, 2:6] = at_step[0], -at_step[1]
        A[4:8, 2:6], A[4:8, 6:8] = at_load[0], -at_load[1]
        rhs[7] = -LOAD / EI  # w'''(a-) - w'''(a+) = F / EI
    else:
        A[0:4, 0:2], A[0:4, 2:6] = at_load[0], -at_load[1]
        A[4:8, 2:6], A[4:8, 6:8] = at_step[0], -at_step[1]
        rhs[3] = -LOAD / EI
    c = np.linalg.solve(A, rhs)
    lo, hi = min(0.0, a), max(0.0, a)
    x = np.atleast_1d(x)
    w = np.empty(len(x))
    for i, xi in enumerate(x):
        if xi <= lo:
            w[i] = basis(left_k, xi, False)[0] @ c[0:2]
        elif xi <= hi:
            w[i] = four(mid_b, xi)[0] @ c[2:6]
        else:
            w[i] = basis(right_k, xi, True)[0] @ c[6:8]
    return w


@pytest.fixture(scope="module")
def benchmark_run():
    line = rb.join_tracks(
        [(_winkler_track("soft", K_SOFT), 60.0), (_winkler_track("stiff", K_STIFF), 60.0)],
        name="rose_benchmark",
    )
    ds = rb.simulate(
        track=line,
        model="half_axle",
        vehicle=_load_vehicle(),
        speed=SPEED,
        profile="smooth",
        dt=2e-4,  # quasi-static (10 m/s): the bound lowered to 3 steps per period of 1.5 kHz
        steps_per_period=3,
        x_start=15.0,
    )
    return line, ds


def test_rose_benchmark_far_field(benchmark_run):
    """Far-field deflections within 0.5 % of F beta / (2 k): 3.98 mm and 0.707 mm."""
    line, ds = benchmark_run
    w = ds["max_rail_deflection_along_track"].values
    x = line.x_sleepers
    soft = w[(x > 25.0) & (x < 45.0)]
    stiff = w[(x > 75.0) & (x < 100.0)]
    for got, k, expected in ((soft, K_SOFT, 3.98e-3), (stiff, K_STIFF, 0.707e-3)):
        closed = _winkler_closed_form(k / SPACING)
        assert closed == pytest.approx(expected, rel=2e-3)  # the rounded values
        # 0.5 %: the discrete supports (beta s = 0.18 and 0.31) and 10 m/s against a critical
        # speed of 230 m/s leave less than that
        np.testing.assert_allclose(got, closed, rtol=5e-3)


def test_rose_benchmark_across_the_step(benchmark_run):
    """The deflection envelope across the step against the exact stepped Winkler beam."""
    line, ds = benchmark_run
    x_step = 60.0
    x = line.x_sleepers
    near = (x > x_step - 12.0) & (x < x_step + 12.0)
    got = ds["max_rail_deflection_along_track"].values[near]
    loads = np.arange(-15.0, 15.0, 0.05)  # load positions relative to the step
    exact = np.max(
        [_stepped_beam(x[near] - x_step, a, K_SOFT / SPACING, K_STIFF / SPACING) for a in loads], axis=0
    )
    scale = _winkler_closed_form(K_SOFT / SPACING)
    # 1 % of the soft side's deflection: the discrete springs near the step, the 5 cm scan
    # of load positions and the load's quasi-static dynamics
    np.testing.assert_allclose(got, exact, atol=0.01 * scale)
    assert np.all(np.diff(exact[x[near] < x_step - 3.0]) <= 1e-9)  # it falls towards the stiff side


def test_stepped_beam_solution_is_the_closed_form_far_from_the_step():
    k = K_SOFT / SPACING
    w = _stepped_beam([-30.0], -30.0, k, k * 10)[0]
    assert w == pytest.approx(_winkler_closed_form(k), rel=1e-9)
    w_uniform = _stepped_beam([2.0], 1.0, k, k)[0]  # k1 = k2: the infinite uniform beam
    beta = (k / (4 * EI)) ** 0.25
    closed = LOAD * beta / (2 * k) * math.exp(-beta) * (math.cos(beta) + math.sin(beta))
    assert w_uniform == pytest.approx(closed, rel=1e-9)


# --- segments of the bundled tracks --------------------------------------------------------
def test_each_segment_far_from_the_junction_is_its_uniform_track():
    line = rb.join_tracks([("ballast", 40.0), ("rheda2000", 40.0)])
    from railbook.track import assemble

    tm = assemble(line, 2)
    for x_far, name in ((20.1, "ballast"), (60.125, "rheda2000")):
        ref = assemble(name, 2)
        # a wheel load on a sleeper far from the junction and the line's ends
        xs = line.x_sleepers
        k = int(np.argmin(np.abs(xs - x_far)))
        load = np.zeros(tm.n_dof)
        load[tm.pad_rail_dof[k]] = 1e5
        u = tm.static_solve(load)
        load_ref = np.zeros(ref.n_dof)
        j = int(np.argmin(np.abs(ref.x_sleepers)))
        load_ref[ref.pad_rail_dof[j]] = 1e5
        u_ref = ref.static_solve(load_ref)
        # 1e-6 of the deflection: the junction and the ends are 20 m away (exp(-beta 20 m))
        assert u[tm.pad_rail_dof[k]] == pytest.approx(u_ref[ref.pad_rail_dof[j]], rel=1e-6)


def test_layout_of_a_line():
    line = rb.join_tracks([("ballast", 30.0), ("aftrav", 32.5)])
    xs = line.x_sleepers
    assert line.n_supports == 50 + 50 and line.length == 62.5
    np.testing.assert_allclose(xs[:2], [0.3, 0.9])
    np.testing.assert_allclose(np.diff(xs)[48:51], [0.6, 0.625, 0.65])  # the junction bay: the mean
    np.testing.assert_allclose(xs[-1], 62.5 - 0.325)
    tm = rb.assemble(line, 2)
    assert tm.track is line and len(tm.x_sleepers) == 100
    assert (tm.support_bottom[:50] == -1).all()  # ballast: sleeper on ballast to ground


def test_a_line_runs_and_its_envelopes_cover_it():
    line = rb.join_tracks([("ballast", 50.0), ("rheda2000", 50.0)])
    ds = rb.simulate(track=line, speed=250.0, profile="D1", run_in=0)
    assert ds.x_wheel.values.min() == pytest.approx(5.0) and ds.x_wheel.values.max() == pytest.approx(95.0)
    for v in (
        "max_pad_force_along_track",
        "max_support_force_along_track",
        "max_rail_deflection_along_track",
    ):
        assert ds[v].sizes["sleeper"] == line.n_supports
    d = rb.daf(ds)
    # away from the ends and the junction (where the local segment's statics are not the line's)
    plain = (ds.x_sleeper > 15) & (ds.x_sleeper < 85) & (np.abs(ds.x_sleeper - 50.0) > 5.0)
    daf_pad = d.daf_pad_along_track.where(plain)
    assert 0.9 < float(daf_pad.min()) and float(daf_pad.max()) < 1.5
    # the slab carries its support force on the platform: lower than the ballast's, sleeper for sleeper
    sup = ds.max_support_force_along_track
    assert float(sup.where(ds.x_sleeper > 60).mean()) < 0.7 * float(
        sup.where((ds.x_sleeper > 10) & (ds.x_sleeper < 40)).mean()
    )


def test_envelopes_within_reach_equal_those_over_every_pad(monkeypatch):
    """ENVELOPE_REACH leaves the envelopes as they are over every pad, to round-off."""
    line = rb.join_tracks([("ballast", 45.0), ("rheda2000", 45.0)])
    case = rb.make_case(track=line, speed=300.0, profile="D2", run_in=0)
    from railbook.passage import run

    near = run(case)
    monkeypatch.setattr(integration, "ENVELOPE_REACH", 1e9)
    every = run(case)
    for v in (
        "max_pad_force_along_track",
        "max_support_force_along_track",
        "max_rail_deflection_along_track",
    ):
        a, b = near[v].values, every[v].values
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())


# --- voids -----------------------------------------------------------------------------------
def test_a_void_of_zero_gap_is_the_intact_track():
    intact = rb.vary_supports("ballast", "ballast_stiffness", np.ones(150))
    zero = rb.hanging_sleepers("ballast", x=45.0, gap=0.0)
    kw = dict(speed=300.0, profile="D2", x_start=10.0, x_end=80.0, run_in=0)
    a = rb.simulate(track=intact, **kw)
    b = rb.simulate(track=zero, **kw)
    assert np.array_equal(a.contact_force.values, b.contact_force.values)
    assert np.array_equal(a.max_support_force_along_track.values, b.max_support_force_along_track.values)


def test_a_very_large_gap_is_a_missing_support():
    big = rb.hanging_sleepers("ballast", x=45.0, gap=GAP_MAX)
    k = np.ones(150)
    i = int(np.argmin(np.abs(big.x_sleepers - 45.0)))
    k[i] = 1e-9  # the ballast spring and damper of that sleeper all but gone
    missing = rb.vary_supports(rb.vary_supports("ballast", "ballast_stiffness", k), "ballast_damping", k)
    kw = dict(speed=300.0, profile="D1", x_start=20.0, x_end=70.0, run_in=0)
    a, b = rb.simulate(track=big, **kw), rb.simulate(track=missing, **kw)
    assert float(a.max_support_force_along_track[i]) == 0.0  # the gap never closed
    # 1e-6: the missing support keeps 1e-9 of the ballast's spring and damper
    np.testing.assert_allclose(a.contact_force.values, b.contact_force.values, rtol=1e-6)


def test_a_void_loads_its_neighbours_and_converges_with_the_time_step():
    """A 1 mm void: the neighbours carry more (the literature: up to about 70 %, Sysyn et al.
    2021), the hanging sleeper hits the ballast when the gap closes, and its largest force
    converges as the time step is halved."""
    x = 45.0
    line = rb.hanging_sleepers("ballast", x=x, gap=1e-3)
    i = int(np.argmin(np.abs(line.x_sleepers - x)))
    intact = rb.simulate(
        speed=200.0,
        profile="smooth",
        track=rb.vary_supports("ballast", "ballast_stiffness", np.ones(150)),
        x_start=25.0,
        x_end=65.0,
    )
    forces = []
    for dt in (4e-5, 2e-5, 1e-5):
        ds = rb.simulate(track=line, speed=200.0, profile="smooth", x_start=25.0, x_end=65.0, dt=dt)
        forces.append(ds.max_support_force_along_track.values[[i - 1, i, i + 1]])
    forces = np.array(forces)
    ref = intact.max_support_force_along_track.values[[i - 1, i, i + 1]]
    assert forces[-1][0] > 1.1 * ref[0] and forces[-1][2] > 1.1 * ref[2]  # the neighbours carry more
    assert forces[-1][1] < ref[1]  # the hanging sleeper less
    change = np.abs(np.diff(forces, axis=0)) / ref.max()
    assert change[-1].max() < 0.01  # halving dt once more moves them by less than 1 %
    assert change[-1].max() <= change[0].max() + 1e-6  # and by less than the halving before


def _dense_pgs(d, cm, nw, kh, ke, b, gap, F):
    """solve_contacts as it was written before it skipped the unknowns carrying no force: every
    sweep sums over all of them (the linear contact law)."""
    from railbook.contact import solve_scalar, solve_support

    n = len(d)
    for _ in range(500):
        change, scale = 0.0, 1e-30
        for i in range(n):
            di = d[i]
            for j in range(n):
                if j != i:
                    di -= cm[i, j] * F[j]
            if i < nw:
                fi = solve_scalar(di, cm[i, i], 0, kh[i], 0.0)
            else:
                fi = solve_support(di, cm[i, i], ke[i - nw], b[i - nw], gap[i - nw])
            change, scale = max(change, abs(fi - F[i])), max(scale, abs(fi))
            F[i] = fi
        if change <= 1e-12 * scale:
            break


def test_the_contact_solve_over_wheels_and_voids_is_the_dense_one():
    """The projected Gauss-Seidel sums only over the unknowns that carry a force (most voids
    hang free): bit for bit the sweep over all of them, whichever start and however many
    voids close or open on the way."""
    from railbook.contact import solve_contacts

    rng = np.random.default_rng(3)
    for trial in range(200):
        nw, nu = int(rng.integers(1, 5)), int(rng.integers(1, 30))
        n = nw + nu
        a = rng.normal(size=(n, n)) * 1e-9
        cm = a @ a.T + np.diag(rng.uniform(1e-9, 3e-9, n))  # symmetric positive definite [m/N]
        d = rng.normal(0.0, 2e-4, n)  # free compressions [m]: some wheels and voids open
        kh = np.full(nw, 1.46e9)
        ke, b = rng.uniform(5e7, 2e8, nu), rng.normal(0.0, 1e3, nu)
        gap = rng.uniform(0.0, 1e-4, nu)
        start = np.where(rng.random(n) < 0.3, rng.uniform(0.0, 1e5, n), 0.0)  # last step's forces
        want, got = start.copy(), start.copy()
        _dense_pgs(d, cm, nw, kh, ke, b, gap, want)
        solve_contacts(d, cm, nw, 0, kh, np.zeros(nw), ke, b, gap, got)
        assert np.array_equal(got, want), trial


def test_windows_whose_voids_differ_in_depth_share_their_system():
    """railbook.window's models of one content with other voids' depths: one TrackSystem kept
    (its matrices, factors and void columns), each with its own gaps."""
    import dataclasses

    from railbook.track import track_model

    tm = track_model(rb.hanging_sleepers("ballast", x=30.0, gap=1e-3), 2)
    deeper = dataclasses.replace(tm, gaps=np.where(tm.gaps > 0, 2e-3, 0.0))
    a, b = integration.track_system(tm, 5e-5), integration.track_system(deeper, 5e-5)
    assert a.Kr is b.Kr and a.ucols is b.ucols
    assert a.void_gap.tolist() == [1e-3] and b.void_gap.tolist() == [2e-3]
    assert integration.track_system(tm, 2.5e-5).Kr is not a.Kr  # another time step: its own


# --- random fields and factors ---------------------------------------------------------------
def test_random_field_is_reproducible_with_its_statistics():
    f = rb.random_field(cov=0.25, correlation_length=20.0, seed=3)
    x = np.arange(0.0, 40000.0, 0.6)
    a, b = f.sample(x), f.sample(x)
    assert np.array_equal(a, b) and a.min() > 0
    # mean 1, cov 0.25 (lognormal): 40 km of 20 m correlation length = 2000 lengths, so the
    # sample mean and cov are within about 3 / sqrt(2000) ~ 7 % of the cov
    assert a.mean() == pytest.approx(1.0, abs=0.02) and a.std() / a.mean() == pytest.approx(0.25, rel=0.1)
    z = np.log(a)
    lag = int(20.0 / 0.6)
    r = np.corrcoef(z[:-lag], z[lag:])[0, 1]
    assert r == pytest.approx(math.exp(-lag * 0.6 / 20.0), abs=0.05)  # exponential correlation


def test_vary_supports_by_a_function_and_a_graded_zone():
    line = rb.vary_supports("ballast", "pad_stiffness", lambda x: 1.0 + 0.01 * x)
    assert line.factor("pad_stiffness")[10] == pytest.approx(1.0 + 0.01 * line.x_sleepers[10])
    tm = rb.assemble(line, 2)
    assert tm.pad_stiffness[10] == pytest.approx(100e6 * (1.0 + 0.01 * line.x_sleepers[10]))
    z = rb.graded_zone(length=6.0, field="ballast_stiffness", factor=4.0, steps=2, side="before")
    line = rb.join_tracks([("ballast", 30.0), ("rheda2000", 30.0)], transition=z)
    f = line.factor("ballast_stiffness")
    xs = line.x_sleepers
    assert f[xs < 24.0].max() == 1.0
    np.testing.assert_allclose(f[(xs > 27.0) & (xs < 30.0)], 4.0)  # next to the junction: the factor
    np.testing.assert_allclose(f[(xs > 24.0) & (xs < 27.0)], 2.0)  # one step out: its square root


def test_a_line_file(tmp_path):
    p = tmp_path / "approach.toml"
    p.write_text(
        """name = "bridge_approach"
description = "ballast to slab with a graded zone and a void"
[[segments]]
track = "ballast"
length = { value = 30.0, unit = "m", source = "test" }
[[segments]]
track = "rheda2000"
length = { value = 0.0325, unit = "km", source = "test" }
[transition]
length = { value = 6.0, unit = "m", source = "test" }
field = "ballast_stiffness"
factor = { value = 2.0, unit = "1", source = "test" }
steps = 3
[[voids]]
x = { value = 29.7, unit = "m", source = "test" }
gap = { value = 1.5, unit = "mm", source = "test" }
""",
        encoding="utf-8",
    )
    line = rb.load_track(p)
    assert isinstance(line, Line) and line.name == "bridge_approach" and line.length == pytest.approx(62.5)
    assert line.gap().max() == pytest.approx(1.5e-3) and line.factor(
        "ballast_stiffness"
    ).max() == pytest.approx(2.0)
    assert rb.load_track(str(p)) is line  # parsed once (cached until the file changes)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: rb.join_tracks([("ballast", 0.0)]), r"segments\[0\] length = 0.0 is not allowed"),
        (lambda: rb.join_tracks([("ballast", -5.0)]), r"segments\[0\] length = -5.0 is not allowed"),
        (lambda: rb.join_tracks([("ballast", 0.3)]), r"at least the sleeper spacing"),
        (lambda: rb.join_tracks([]), r"segments = \[\] is not allowed"),
        (lambda: rb.join_tracks([("nope", 10.0)]), r"track = 'nope' is neither a bundled track"),
        (
            lambda: rb.hanging_sleepers("ballast", x=200.0, gap=1e-3),
            r"x = 200.0 m is not allowed; it lies outside",
        ),
        (lambda: rb.hanging_sleepers("ballast", x=10.0, gap=-1e-3), r"gap = -0.001 is not allowed"),
        (lambda: rb.hanging_sleepers("ballast", x=10.0, gap=0.2), r"gap = 0.2 is not allowed"),
        (lambda: rb.random_field(cov=-0.1), r"cov = -0.1 is not allowed"),
        (lambda: rb.random_field(correlation_length=0.0), r"correlation_length = 0.0 is not allowed"),
        (
            lambda: rb.random_field(cov=0.5, distribution="normal"),
            r"cov = 0.5 is not allowed; it must be at most 0.3",
        ),
        (
            lambda: rb.vary_supports("ballast", "ballast_stifness", np.ones(150)),
            r"field = 'ballast_stifness' is not allowed",
        ),
        (
            lambda: rb.vary_supports("rheda2000", "ballast_stiffness", np.ones(150)),
            r"none of its segments' topologies",
        ),
        (
            lambda: rb.vary_supports("ballast", "pad_stiffness", np.ones(3)),
            r"values = .* is not allowed; it must be 150 factors",
        ),
        (
            lambda: rb.vary_supports("ballast", "pad_stiffness", -np.ones(150)),
            r"the factors of 'pad_stiffness' must be",
        ),
        (lambda: rb.graded_zone(length=5.0, field="nope"), r"field = 'nope' is not allowed"),
        (
            lambda: rb.simulate(track=rb.join_tracks([("ballast", 8.0)])),
            r"x_end = .* is not allowed; it must be larger",
        ),
    ],
)
def test_bad_line_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_a_line_too_long_for_memory(monkeypatch):
    monkeypatch.setenv("RAILBOOK_MAX_MEMORY_GB", "0.05")
    line = rb.join_tracks([("ballast", 2000.0), ("rheda2000", 2000.0)])
    with pytest.raises(ValueError, match=r"would need about .* GB of memory; the limit is 0.05 GB"):
        rb.make_case(track=line, speed=300.0)


def test_receptance_along_a_line():
    """receptance(line, f, x=...): far from the junction and the ends each segment's static
    receptance is its uniform track's (0.1 %: the static influence decays within a few
    metres); a position off the line is refused."""
    line = rb.join_tracks([("ballast", 60.0), ("rheda2000", 60.0)])
    for x, name in ((25.0, "ballast"), (95.0, "rheda2000")):
        for position in ("sleeper", "midspan"):
            a = rb.receptance(line, [0.0], position, x=x)
            assert abs(a.attrs["x"] - x) < 0.65
            b = rb.receptance(name, [0.0], position)
            assert abs(a.values[0]) == pytest.approx(abs(b.values[0]), rel=1e-3)
    assert 59.7 < rb.receptance(line, [0.0]).attrs["x"] < 60.4  # the junction's bay, at the middle
    with pytest.raises(ValueError, match=r"x = 500.0 m is not allowed"):
        rb.receptance(line, [0.0], x=500.0)
