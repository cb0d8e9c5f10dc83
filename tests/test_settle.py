"""Settlement that changes the track (railbook.design.settle): the closed loop's step
converging, a uniform line settling uniformly, feedback against the one-way method at a
ballast -> slab transition, one car standing for its train, resume, and bad input.

The laws' closed forms are tested in tests/test_settlement_laws.py. The lines here are
short and the days few: most tests run the quarter bogie (two wheels 2.5 m apart: a 30 m
line is enough); the full car (wheels over 19.9 m) where the car's own dynamics matter.
"""

import dataclasses
import shutil
import warnings

import numpy as np
import pytest
import xarray as xr

import railbook as rb
from railbook.base.defaults import FREE_RAIL, RAMP_LENGTH
from railbook.design import settle as st
from railbook.design.settle_step import STEP_FILL

#: a Varandas law on 1 kN levels up to 150 kN (the forces here stay below 100 kN): half the
#: default's levels, so that the tests run faster
LAW = rb.varandas(levels=150, max_force=150e3)


def bogie(**kw):
    return rb.traffic(model="quarter_bogie", profile="smooth", **kw)


@pytest.fixture(scope="module")
def transition():
    return rb.join_tracks([("ballast", 15.0), ("rheda2000", 15.0)])


def final(ds):
    return ds["settlement"].isel(day=-1).values


@pytest.fixture(scope="module")
def convergence(transition):
    # runs that differ only in the bound on the largest increment, of both schemes
    bounds = (0.8e-3, 0.4e-3, 0.2e-3, 0.1e-3)
    return bounds, {
        scheme: [
            rb.settle(transition, bogie(), LAW, 1.0, max_increment=b, max_force_change=None, scheme=scheme)
            for b in bounds
        ]
        for scheme in st.SCHEMES
    }


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
def test_adaptive_step_converges(transition, convergence, scheme):
    # both schemes' error falls with the bound on the largest increment (first order: halving
    # the bound about halves it; the explicit one faster once it no longer overshoots)
    bounds, runs = convergence[0], convergence[1][scheme]
    x = transition.x_sleepers
    inside = (x > FREE_RAIL + 2.5) & (x < transition.length - FREE_RAIL - 2.5)
    errors = [np.max(np.abs(final(r) - final(runs[-1]))[inside]) for r in runs[:-1]]
    assert errors[0] > errors[1] > errors[2] > 0, errors
    slope = np.polyfit(np.log(bounds[:-1]), np.log(errors), 1)[0]
    assert slope > 0.8, (errors, slope)
    assert errors[-1] < 0.01e-3  # 0.2 mm steps: within 10 um of 0.1 mm steps (2.7 mm settled)
    steps = [r.attrs["steps"] for r in runs]
    assert steps == sorted(steps) and steps[-1] > 2 * steps[0]
    assert all(r.attrs["scheme"] == scheme for r in runs)
    for r in runs:  # every step but the last within STEP_FILL of the bound
        inc = np.max(np.diff(r["settlement"].values, axis=0), axis=1)
        bound = r.attrs["max_increment"]
        assert np.all(inc <= bound * (1 + 1e-12)) and np.all(inc[:-1] >= STEP_FILL * bound)


def test_implicit_step_does_not_overshoot(transition, convergence):
    # at the longest steps the explicit scheme overshoots into hanging sleepers (its error 7 x
    # the implicit one's here; 19.0 against 6.9 mm on benchmarks/settle_steps.py's 70 m line,
    # 6.6 converged); at the shortest the two agree
    x = transition.x_sleepers
    inside = (x > FREE_RAIL + 2.5) & (x < transition.length - FREE_RAIL - 2.5)
    imp, exp = convergence[1]["implicit"], convergence[1]["explicit"]
    err = {k: np.max(np.abs(final(r[0]) - final(r[-1]))[inside]) for k, r in (("i", imp), ("e", exp))}
    assert err["i"] < 0.25 * err["e"], err
    assert np.max(np.abs(final(imp[-1]) - final(exp[-1]))[inside]) < 0.01e-3


def test_steps_of_at_most_max_step_converge(transition):
    # max_step bounds the days of a step: without the force control, every step lasts max_step
    # once the bound no longer binds (the first trains on the fresh track settle more: their
    # steps are bound by max_increment), as a study in fixed steps makes them, the last the days
    # that remain; the error of fixed steps falls with them (more slowly than in proportion:
    # 9.2, 5.6 and 2.4 um from steps of 0.0125 days for 0.1, 0.05 and 0.025 days, of 2.74 mm)
    steps = (0.1, 0.05, 0.025, 0.0125)
    runs = [
        rb.settle(transition, bogie(), LAW, 1.0, max_force_change=None, max_step=h, progress=False)
        for h in steps
    ]
    x = transition.x_sleepers
    inside = (x > FREE_RAIL + 2.5) & (x < transition.length - FREE_RAIL - 2.5)
    for r, h in zip(runs, steps):
        days = np.diff(r["day"].values)
        assert r.attrs["max_step"] == h and np.all(days <= h * (1 + 1e-12))
        fixed = np.isclose(days, h, rtol=1e-9, atol=0)
        assert np.all(fixed[np.argmax(fixed) : -1]) and fixed.sum() >= 0.7 / h
        inc = np.max(np.diff(r["settlement"].values, axis=0), axis=1)
        assert np.all(inc[~fixed][:-1] >= STEP_FILL * r.attrs["max_increment"])  # bound-limited
    errors = [np.max(np.abs(final(r) - final(runs[-1]))[inside]) for r in runs[:-1]]
    assert errors[0] > errors[1] > errors[2] > 0, errors
    slope = np.polyfit(np.log(steps[:-1]), np.log(errors), 1)[0]  # 0.97 (from the finest: its
    # own error counts in each)
    assert slope > 0.7 and errors[-1] < 5e-6, (errors, slope)
    # with the force control, a rejected step is tried again shorter than max_step too
    tight = rb.settle(transition, bogie(), LAW, 1.0, max_step=0.05, max_force_change=0.002, progress=False)
    days = np.diff(tight["day"].values)
    assert tight.attrs["rejected_steps"] > 0 and np.all(days <= 0.05 * (1 + 1e-12))
    assert np.sum(days < 0.05 * (1 - 1e-9)) > 10  # 36 of 47 here
    # a max_step no step reaches changes nothing
    free = rb.settle(transition, bogie(), LAW, 1.0, max_force_change=None, progress=False)
    long = rb.settle(transition, bogie(), LAW, 1.0, max_force_change=None, max_step=5.0, progress=False)
    np.testing.assert_array_equal(final(long), final(free))
    assert free.attrs["max_step"] == "none"


def test_force_sensitivity_is_the_rest_states_own():
    # J[:, j] is how the supports' forces change as support j's surface is lowered, all in
    # contact: the rest state's active-set solve, lowered by a micrometre (too little to open
    # a void under the track's weight), gives the same; a uniform lowering changes nothing
    from railbook.design.settled_track import SettledTrack

    line = rb.join_tracks([("ballast", 12.0), ("rheda2000", 12.0)])
    track = SettledTrack(line, 2, 9.81)
    J = track.force_sensitivity(chunk=7)  # chunks of columns give the same as one
    np.testing.assert_array_equal(J, track.force_sensitivity())
    np.testing.assert_allclose(J, J.T, rtol=0, atol=1e-9 * np.abs(J).max())  # Maxwell-Betti
    np.testing.assert_allclose(J.sum(axis=1), 0.0, atol=1e-9 * np.abs(J).max())
    d = 1e-6
    for j in (5, 19, 20, 30):  # ballast, the last ballast and first slab supports, the slab
        lowered = track.rest(np.where(np.arange(line.n_supports) == j, d, 0.0))
        assert lowered["closed"].all()
        change = (lowered["force"] - track.reference["force"]) / d
        np.testing.assert_allclose(change, J[:, j], rtol=0, atol=1e-6 * abs(J[j, j]))
    assert np.all(np.diag(J) < 0)  # lowered, a support carries less


def test_uniform_line_settles_uniformly():
    # the full car over a uniform ballast line on a smooth rail: every sleeper passed by every
    # wheel at full speed settles alike. Left out are the ends where the car starts and stops:
    # before FREE_RAIL + span + RAMP_LENGTH it stands still at the start (a static envelope)
    # and runs in, and within FREE_RAIL + span of the end its wheels stop short of the sleepers
    # (and those beyond FREE_RAIL never see a wheel): those sleepers settle less, which the
    # closed loop feeds back over a few metres
    line = rb.join_tracks([("ballast", 80.0)])
    span = 19.875
    ds = rb.settle(line, rb.traffic(profile="smooth"), LAW, 1.0, max_increment=1e-3)
    x = ds["x_sleeper"].values
    inside = (x > FREE_RAIL + span + RAMP_LENGTH) & (x < line.length - FREE_RAIL - span)
    s = final(ds)[inside]
    assert inside.sum() > 35 and s.mean() > 2e-3
    # the envelope of a passage varies by about 1 % from sleeper to sleeper (where the wheels
    # stand at the time steps), and the law's 1 kN levels round each force up: noise, no pattern
    assert np.std(s) < 0.005 * s.mean() and np.ptp(s) < 0.02 * s.mean(), (np.std(s), np.ptp(s), s.mean())
    thirds = np.array_split(s, 3)
    assert abs(thirds[0].mean() - thirds[2].mean()) < 0.002 * s.mean()  # no drift from the ends
    rail = ds["rail_level"].isel(day=-1).values[inside]  # the rail follows, nothing hangs
    assert abs(rail.mean() - s.mean()) < 0.002 * s.mean() and np.std(rail) < 0.005 * s.mean()
    assert np.all(ds["gap"].isel(day=-1).values[inside] == 0.0)


def test_feedback_against_one_way_at_a_transition():
    # ballast -> Rheda 2000 under the full car: both methods settle most near the junction on
    # the ballast side; the closed loop settles more there, and on the slab next to it
    line = rb.join_tracks([("ballast", 35.0), ("rheda2000", 35.0)])
    law = {"ballast": LAW, "rheda2000": rb.li_selig(support_width=0.65, support_length=1.4, depth=0.8)}
    loop = rb.settle(line, rb.traffic(profile="smooth"), law, 2.0, max_increment=0.25e-3)
    one_way = rb.settle(line, rb.traffic(profile="smooth"), law, 2.0, feedback=False)
    x = loop["x_sleeper"].values
    near = (x > 31.0) & (x < 35.0)  # the ballast within 4 m of the junction
    far = (x > 25.0) & (x < 29.0)  # the ballast beyond
    slab = (x > 35.0) & (x < 38.0)  # the slab within 3 m
    for ds in (loop, one_way):
        s = final(ds)
        assert s[near].max() > 1.05 * s[far].mean()
        assert s[near].max() > 3 * s[slab].max()
        assert np.argmax(np.where((x > 25.0) & (x < 45.0), s, 0.0)) in np.flatnonzero(near)
    # (1.020 here; 1.023 with 0.1 mm steps, 1.033 explicit ones and 1.027 with 0.05 mm)
    assert final(loop)[near].mean() > 1.015 * final(one_way)[near].mean()
    assert final(loop)[slab].mean() > 1.2 * final(one_way)[slab].mean()
    assert final(loop)[far].mean() == pytest.approx(final(one_way)[far].mean(), rel=0.01)
    assert loop.attrs["feedback"] == 1 and one_way.attrs["feedback"] == 0
    # the one-way method's forces are the initial line's throughout, the loop's follow it
    f = one_way["peak_support_force"].values
    assert np.array_equal(f[0], f[-1]) and not np.array_equal(loop["peak_support_force"].values[-1], f[-1])
    assert loop["gap"].isel(day=-1).values[near].max() > 0  # sleepers hang next to the slab


def test_one_car_stands_for_its_train():
    # the envelope of one car against two coupled through the track (the second car's leading
    # bogie 5 m behind the first's trailing one) over the sleepers every wheel of both passes
    line = rb.join_tracks([("ballast", 130.0)])
    one = st.peak_support_forces(line, rb.traffic(simulated_cars=1))
    two = st.peak_support_forces(line, rb.traffic(simulated_cars=2))
    x = one["x_sleeper"].values
    span = 19.875 + 24.775
    inside = (x > FREE_RAIL + span + RAMP_LENGTH) & (x < line.length - FREE_RAIL - span)
    rel = (two.values[0] - one.values[0])[inside] / one.values[0][inside]
    assert inside.sum() > 30
    assert np.max(np.abs(rel)) < 0.02 and abs(rel.mean()) < 0.01, (rel.mean(), np.abs(rel).max())


def test_resume_gives_the_uninterrupted_result(transition, tmp_path):
    whole = rb.settle(transition, bogie(), LAW, 1.0, max_increment=0.5e-3)
    assert whole.attrs["steps"] >= 4

    def stop_at_3(day, days, step):
        if step == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rb.settle(transition, bogie(), LAW, 1.0, max_increment=0.5e-3, cache=tmp_path, progress=stop_at_3)
    seen = []
    again = rb.settle(
        transition,
        bogie(),
        LAW,
        1.0,
        max_increment=0.5e-3,
        cache=tmp_path,
        progress=lambda *a: seen.append(a),
    )
    assert seen[0][2] == 3  # continued from the last finished step
    xr.testing.assert_identical(again, whole)
    # a damaged step is recomputed from the one before it
    (folder,) = tmp_path.iterdir()
    (folder / "step-00002.npz").write_bytes(b"not a step")
    with pytest.warns(RuntimeWarning, match="corrupted"):
        third = rb.settle(transition, bogie(), LAW, 1.0, max_increment=0.5e-3, cache=tmp_path)
    xr.testing.assert_identical(third, whole)
    # so is a step cut short (a damaged zip), or one copied into another's place (its days
    # do not grow)
    step2 = folder / "step-00002.npz"
    for damage in (
        lambda: step2.write_bytes(step2.read_bytes()[:100]),
        lambda: shutil.copy(folder / "step-00001.npz", step2),
    ):
        damage()
        with pytest.warns(RuntimeWarning, match="step-00002.npz is corrupted"):
            again = rb.settle(transition, bogie(), LAW, 1.0, max_increment=0.5e-3, cache=tmp_path)
        xr.testing.assert_identical(again, whole)
    # a file where the run's folder of steps belongs is refused, naming the cache
    key_folder = tmp_path.parent / f"{tmp_path.name}-other"
    key_folder.mkdir()
    (key_folder / f"settle-{'ab' * 16}").write_text("")
    with pytest.raises(ValueError, match="^cache = .* is not allowed"):
        st._Steps(key_folder, "ab" * 32)
    # another argument is another run
    other = rb.settle(transition, bogie(), LAW, 1.0, max_increment=0.4e-3, cache=tmp_path)
    assert len(list(tmp_path.iterdir())) == 2 and other.attrs["steps"] != whole.attrs["steps"]


def test_result_layout_and_two_traffic_types(transition):
    fast, slow = bogie(per_day=40, name="fast"), bogie(per_day=20, speed=160.0, cars=4, name="slow")
    ds = rb.settle(transition, [fast, slow], {"ballast": LAW, "rheda2000": rb.li_selig()}, 0.5)
    assert ds["peak_support_force"].dims == ("day", "traffic", "sleeper")
    assert list(ds["traffic"].values) == ["fast", "slow"]
    assert ds["settlement"].dims == ("day", "sleeper") and ds["day"].values[-1] == 0.5
    np.testing.assert_allclose(ds["cycles"].isel(day=-1), [0.5 * 40 * 32, 0.5 * 20 * 16])
    assert np.all(ds["settlement"].isel(day=0) == 0) and np.all(ds["rail_level"].isel(day=0) == 0)
    assert np.all(np.diff(ds["settlement"].values, axis=0) >= 0)
    # the static share of the track's weight sums to the weight; the law sees it added
    w = ds["static_support_force"].isel(day=0).sum().item()
    assert w == pytest.approx(ds.attrs["track_mass"] * 9.81, rel=1e-9)
    for key in ("law", "traffic", "method", "flagged", "max_increment"):
        assert key in ds.attrs


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: rb.traffic(per_day=0), "per_day = 0 is not allowed"),
        (lambda: rb.traffic(per_day=-3), "per_day"),
        (lambda: rb.traffic(per_day=1e300), r"per_day = 1e\+300 is not allowed.*<= 10000"),
        (lambda: rb.settle("ballast", dataclasses.replace(bogie(), per_day=0.0), LAW, 1), "per_day = 0.0"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, progress=lambda: None), r"taking \(day, days, step\)"),
        (
            lambda: rb.settle("ballast", bogie(), LAW, 1, feedback=False, max_force_change="x"),
            "max_force_change",
        ),
        (lambda: rb.traffic(speed=600.0), "speed"),
        (lambda: rb.traffic(model="tram"), "model = 'tram'"),
        (lambda: rb.traffic(cars=0), "cars = 0"),
        (lambda: rb.traffic(simulated_cars=9), "simulated_cars = 9"),
        (lambda: rb.traffic(model="bogie", simulated_cars=2), "cars = 2 is not allowed with model"),
        (lambda: rb.traffic(profile="D3"), "profile"),
        (lambda: rb.traffic(contact="soft"), "contact"),
        (lambda: rb.settle("ballast", bogie(), LAW, 0.0), "days = 0.0 is not allowed"),
        (lambda: rb.settle("ballast", bogie(), LAW, -1), "days = -1"),
        (lambda: rb.settle("ballast", bogie(), LAW, float("nan")), "days = nan"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_increment=0), "max_increment = 0"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_step=0), "max_step = 0 is not allowed"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_step=-0.5), "max_step = -0.5"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_step=float("inf")), "max_step = inf"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_step="1"), "max_step = '1'"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, max_step=True), "max_step = True"),
        (
            lambda: rb.settle("ballast", bogie(), LAW, 100, max_step=0.01),
            r"max_step = 0.01 is not allowed; it must be at least days / max_steps = 0.05 day",
        ),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, feedback="yes"), "feedback"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, progress="bar"), "progress"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, scheme="rk4"), "scheme = 'rk4'.*implicit, explicit"),
        (lambda: rb.settle("ballast", bogie(), LAW, 1, feedback=False, scheme=None), "scheme = None"),
        (lambda: rb.settle(42, bogie(), LAW, 1), "line = 42 is not allowed"),
        (lambda: rb.settle("ballast", [], LAW, 1), "traffic"),
        (lambda: rb.settle("ballast", "hs17t", LAW, 1), "traffic = 'hs17t'"),
        (lambda: rb.settle("ballast", [bogie(), bogie()], LAW, 1), "distinct names"),
        (lambda: rb.settle("ballast", bogie(), "varandas", 1), "law = 'varandas'"),
        (lambda: rb.settle("ballast", bogie(), {"rheda2000": LAW}, 1), r"\['ballast'\] have none"),
        (
            lambda: rb.settle("ballast", bogie(), {"ballast": LAW, "balast": LAW}, 1),
            r"\['balast'\] is neither",
        ),
    ],
)
def test_bad_input_is_refused_before_computing(call, match, monkeypatch):
    def no_passage(*a, **k):  # nothing may run before the arguments are checked
        raise AssertionError("a passage ran")

    monkeypatch.setattr(st._Dynamics, "peaks", no_passage)
    with pytest.raises(ValueError, match=match):
        call()


def test_unknown_law_parameter_and_cache_file(tmp_path):
    with pytest.raises(TypeError, match="alfa"):
        rb.varandas(alfa=0.5)
    with pytest.raises(ValueError, match="gamma = -1"):
        rb.sato(gamma=-1.0)
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ValueError, match="cache"):
        rb.settle("ballast", bogie(), LAW, 1.0, cache=f)


def test_a_laws_refusal_names_the_lines_sleeper_and_the_traffic(transition):
    first = int(np.flatnonzero(transition.segment_of_support == 1)[0])  # the first slab sleeper
    name = bogie().name
    with pytest.raises(ValueError, match=rf"at day 0.*forces = .* at \(traffic='{name}', sleeper={first}\)"):
        rb.settle(transition, bogie(), {"ballast": LAW, "rheda2000": rb.varandas(max_force=3000.0)}, 0.1)


def test_nan_forces_are_refused_by_the_law(monkeypatch):
    def nan_peaks(self, rest, voided=None, day=0.0):
        return np.full((len(self.trafs), self.line.n_supports), np.nan)

    monkeypatch.setattr(st._Dynamics, "peaks", nan_peaks)
    name = bogie().name
    with pytest.raises(ValueError, match=rf"at day 0.*forces = nan at \(traffic='{name}', sleeper=0\)"):
        rb.settle("ballast", bogie(), LAW, 1.0)


def test_a_rail_settled_beyond_what_a_passage_takes_stops_the_run(transition, monkeypatch):
    # the settled rail enters the passage as a profile, bounded by MAX_PROFILE_AMPLITUDE
    # (5 cm): a run that settles past it stops with the day and the place, not with the
    # profile check's "millimetres?" (here the bound is lowered to 0.1 mm to get there fast)
    monkeypatch.setattr(st, "MAX_PROFILE_AMPLITUDE", 1e-4)
    said = r"on day [0-9.e-]+, the settled rail .* lies [0-9.]+ mm .* beyond the 0\.1 mm"
    with pytest.raises(RuntimeError, match=said):
        rb.settle(transition, bogie(), LAW, 30.0, max_force_change=None)


def test_rest_state_of_a_settled_transition():
    # the ballast settled uniformly by 3 mm against a slab that did not: the rail follows the
    # ballast far from the junction, the sleepers next to the slab hang, the weight is carried
    from railbook.design.settled_track import SettledTrack

    line = rb.join_tracks([("ballast", 15.0), ("rheda2000", 15.0)])
    track = SettledTrack(line, 2, 9.81)
    assert track.load.sum() == pytest.approx(9.81 * track.mass)
    x = line.x_sleepers
    uniform = track.rest(np.full(line.n_supports, 2e-3))
    np.testing.assert_allclose(uniform["rail"] - track.reference["rail"], 2e-3, atol=1e-12)
    rest = track.rest(np.where(x < 15.0, 3e-3, 0.0))
    change = rest["rail"] - track.reference["rail"]
    assert change[x < 10.0] == pytest.approx(3e-3, abs=2e-6)
    assert np.all(rest["gap"][(x > 13.0) & (x < 15.0)] > 0) and np.all(rest["gap"][x < 10.0] == 0)
    assert rest["force"].sum() == pytest.approx(track.load.sum(), rel=1e-9)
    assert np.all(rest["force"] >= 0) and np.all(rest["force"][rest["gap"] > 0] == 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = track.rest(np.where(x < 15.0, 3e-3, 0.0), closed=np.zeros(line.n_supports, bool))
    assert np.array_equal(again["closed"], rest["closed"])


def test_a_support_that_has_hung_stays_unilateral_until_it_carries_again():
    # SettledTrack.voided: the hysteresis that keeps a support resting on its support with no
    # preload (the slab's first one at a settled junction) from flipping between bonded and
    # unilateral on a micrometre of gap
    from railbook.design.settled_track import GAP_TOL, REBOND, VOID_MIN, SettledTrack

    line = rb.join_tracks([("ballast", 15.0), ("rheda2000", 15.0)])
    track = SettledTrack(line, 2, 9.81)
    x = line.x_sleepers
    assert np.all(track.share > 0) and track.share.sum() == pytest.approx(track.load.sum(), rel=1e-9)
    rest = track.rest(np.where(x < 15.0, 3e-3, 0.0))
    hang = rest["gap"] >= GAP_TOL
    assert hang.any() and np.array_equal(track.voided(rest), hang)
    # three supports that hung before, in contact now: with 0.3, 0.49 and 0.51 of their share
    # of the weight, the first two stay unilateral, the third is bonded again
    j = np.flatnonzero(~hang)[:3]
    force = rest["force"].copy()
    force[j] = np.array([0.3, 0.49, 0.51]) * track.share[j]
    before = hang.copy()
    before[j] = True
    again = track.voided({"gap": rest["gap"], "force": force}, before)
    assert REBOND == 0.5 and np.array_equal(again[j], [True, True, False])
    assert np.array_equal(again, hang | np.isin(np.arange(line.n_supports), j[:2]))
    now, clipped = track.line_with(rest["gap"], again)
    g = np.asarray(now.gaps)
    assert clipped == 0 and np.all((g > 0) == again) and np.all(g[again & ~hang] == VOID_MIN)
    np.testing.assert_array_equal(g[hang], rest["gap"][hang])


def test_force_control_is_relative_to_each_sleepers_force():
    # a departure of 30 kN is 10 % at an impact of 300 kN; at a sleeper below the mean peak
    # (81 kN here) it is measured against the mean (30/81 at 50 kN, 2/81 at 5 kN); sleepers no
    # wheel reaches, and those outside `where`, are left out
    from railbook.design.settle_step import force_change

    pred = np.array([[50e3, 300e3, 50e3, 5e3, 0.0, 50e3]])
    where = np.array([True, True, True, True, True, False])
    mean = pred[0, where].mean()  # 81 kN
    assert force_change(pred, pred + [[0, 30e3, 0, 0, 0, 0]], where) == pytest.approx(0.1)
    assert force_change(pred, pred + [[0, 0, 30e3, 0, 0, 0]], where) == pytest.approx(30e3 / mean)
    assert force_change(pred, pred + [[0, 0, 0, 2e3, 0, 0]], where) == pytest.approx(2e3 / mean)
    assert force_change(pred, pred + [[0, 0, 0, 0, 20e3, 0]], where) == 0.0  # unreached before
    assert force_change(pred, pred + [[0, 0, 0, 0, 0, 40e3]], where) == 0.0  # not checked
