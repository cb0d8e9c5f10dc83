"""Settlement laws (railbook.design.settlement): closed forms, the load-histogram memory of
Varandas et al. (2014), the incremental interface, the defaults in data/, and bad input."""

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr

from railbook.design import settlement as st
from railbook.design import settlement_inputs
from railbook.design.settlement import accumulate, li_selig, sato, shenton, varandas

RNG = np.random.default_rng(20240611)


def brute_sum(lo, hi, beta):
    """sum_{k=lo+1}^{hi} k^-beta, term by term, correctly rounded (math.fsum)."""
    return math.fsum(np.arange(lo + 1, hi + 1, dtype=float) ** -beta)


def step(law, forces, cycles, state=None):
    forces = np.atleast_2d(np.asarray(forces, dtype=float))
    state = law.initial_state(forces.shape[1]) if state is None else state
    return law.increment(state, forces, np.atleast_1d(np.asarray(cycles, dtype=float)))


# ---------------------------------------------------------------------------------------------
# sums of n^-beta


@pytest.mark.parametrize("beta", [0.3, 0.82, 1.0, 1.5, 2.5, 6.0])
def test_power_sum_against_brute_force(beta):
    # fsum is correctly rounded; the shifted terms and the Euler-Maclaurin tail add a few
    # roundings of the partial sums (magnitude <= 1e3): 1e-10 relative leaves a wide margin
    for n in (1, 2, 15, 16, 17, 33, 100, 1000, 65535, 100_000):
        assert st._power_sum(0, n, beta) == pytest.approx(brute_sum(0, n, beta), rel=1e-10), n
    lo = RNG.integers(0, 50_000, 20)
    hi = lo + RNG.integers(0, 50_000, 20)
    got = st._power_sum(lo, hi, beta)  # vectorised
    want = [brute_sum(a, b, beta) if b > a else 0.0 for a, b in zip(lo, hi)]
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=0)


def test_power_sum_of_an_element_does_not_depend_on_the_others():
    # the shifts below 16 + 2 ceil(beta) run on the small arguments alone (new load levels
    # among many counted ones): every element bit for bit its sum on its own
    lo = np.concatenate([RNG.integers(0, 40, 30), RNG.integers(10**4, 10**7, 30)]).astype(float)
    hi = lo + RNG.choice([0.0, 0.5, 1.0, 3.0, 3200.0], len(lo))
    for beta in (0.82, 1.0, 2.5):
        got = st._power_sum(lo, hi, beta)
        alone = [float(st._power_sum(a, b, beta)) for a, b in zip(lo, hi)]
        assert got.tolist() == alone


def test_power_sum_large_counts_and_fractions():
    from scipy.special import zeta

    # large N: H(N) = zeta(b) + N^(1-b)/(1-b) + N^-b/2 - b N^(-b-1)/12 + ... (zeta continued
    # to b < 1); the next term is ~1e-40 at N = 1e10, so only the rounding of H remains: 1e-14
    # relative (H is 1.4e7 for b = 0.3, 350 for b = 0.82, where zeta(b) = -5 shows at 3e-12)
    for beta in (0.3, 0.82):
        n = 1e10
        tail = n ** (1 - beta) / (1 - beta) + n**-beta / 2 - beta * n ** (-beta - 1) / 12
        assert st._power_sum(0, n, beta) == pytest.approx(zeta(beta) + tail, rel=1e-14)
    assert st._power_sum(0, 1e10, 1.0) - math.log(1e10) - 0.5e-10 == pytest.approx(np.euler_gamma, abs=1e-11)
    # real counts: the Hurwitz difference (scipy's series converges for beta > 1); 1e-12:
    # both are accurate to a few roundings
    for lo, hi in ((0.25, 7.5), (3.5, 1000.5), (1e4 + 0.3, 2e5)):
        want = zeta(1.5, lo + 1) - zeta(1.5, hi + 1)
        assert st._power_sum(lo, hi, 1.5) == pytest.approx(want, rel=1e-12)
    # a few cycles after very many keep their relative precision (expm1/log1p leading terms),
    # and consecutive ranges add up (to the rounding of the sum)
    big = 1e12
    assert st._power_sum(big, big + 1, 0.82) == pytest.approx((big + 1) ** -0.82, rel=1e-12)
    parts = st._power_sum(big, big + 2.5, 0.82) + st._power_sum(big + 2.5, big + 7, 0.82)
    assert parts == pytest.approx(st._power_sum(big, big + 7, 0.82), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Varandas et al. (2014)


def closed_form(law, force, n):
    """gamma (F/F0)^(alpha+1) H(N)/H(N0), H summed term by term."""
    return law.gamma * (force / law.F0) ** (law.alpha + 1) * brute_sum(0, n, law.beta) / H_N0


H_N0 = brute_sum(0, 1_000_000, 0.82)


def test_varandas_reference_gives_gamma():
    law = varandas()
    assert (law.alpha, law.beta, law.gamma, law.N0, law.F0) == (0.6, 0.82, 0.01, 1e6, 50e3)  # ROSE's, in SI
    ds, _ = step(law, [[law.F0]], [law.N0])
    assert ds[0] == pytest.approx(0.01, rel=1e-12)  # the same sum in numerator and denominator
    s = accumulate(law, xr.DataArray([[50e3, 50e3]], dims=("traffic", "sleeper")), 1e6)
    np.testing.assert_allclose(s.values, 0.01, rtol=1e-12)
    assert s.attrs["units"] == "m"


def test_varandas_constant_amplitude_closed_form():
    law = varandas()
    # 1e-10: H(N0) and H(N) by the law (Euler-Maclaurin) against term-by-term sums (see above)
    for force in (20e3, 80e3, 123.4e3, 300e3):  # 123.4 kN lies between levels: exact all the same
        for n in (1, 7, 1000, 54_321, 1_000_000):
            ds, _ = step(law, [[force]], [n])
            assert ds[0] == pytest.approx(closed_form(law, force, n), rel=1e-10), (force, n)
    # in steps: the sum of the increments is the closed form at the total count
    state, total = law.initial_state(1), 0.0
    for n in (1, 1, 3, 95, 900):
        ds, state = law.increment(state, [[80e3]], [n])
        total += ds[0]
    assert total == pytest.approx(closed_form(law, 80e3, 1000), rel=1e-10)


def per_cycle_memory_model(law, amplitudes):
    """The continuum model cycle by cycle: h(f) from the full histogram of the cycles so far."""
    u = lambda f: (f / law.F0) ** (law.alpha + 1)  # noqa: E731
    past, total, out = [], 0.0, []
    for amp in amplitudes:
        past.append(amp)
        edges = [0.0] + sorted({p for p in past if p <= amp})
        for lo, hi in zip(edges[:-1], edges[1:]):
            h = sum(p >= hi for p in past)  # h(f) on (lo, hi], this cycle included
            total += law.gamma / H_N0 * (u(hi) - u(lo)) * h**-law.beta
        out.append(total)
    return np.array(out)


def test_varandas_against_per_cycle_summation():
    law = varandas(levels=30)  # 10 kN levels; amplitudes on levels: the discrete model is exact
    seqs = RNG.choice([30e3, 50e3, 80e3, 120e3, 200e3], size=(3, 250))
    want = np.array([per_cycle_memory_model(law, seq) for seq in seqs]).T
    state, total, got = law.initial_state(3), np.zeros(3), []
    for amps in seqs.T:  # one cycle per step, a different amplitude at each sleeper
        ds, state = law.increment(state, amps[None, :], [1.0])
        total = total + ds
        got.append(total)
    # the same sums in another order: 1e-12
    np.testing.assert_allclose(np.array(got), want, rtol=1e-12)
    # the same cycles in blocks of constant amplitude (runs of the sequence) at sleeper 0
    state, total = law.initial_state(1), 0.0
    seq = np.repeat([80e3, 200e3, 50e3, 80e3, 30e3], [40, 7, 120, 13, 60])
    runs = np.flatnonzero(np.diff(seq)) + 1
    for block in np.split(seq, runs):
        ds, state = law.increment(state, [[block[0]]], [len(block)])
        total += ds[0]
    assert total == pytest.approx(per_cycle_memory_model(law, seq)[-1], rel=1e-12)


def two_level(law, f1, n1, f2, n2):
    """(gamma/zeta) [(u1 - u2) H(N1) + u2 H(N1 + N2)], the docstring's closed form."""
    u1, u2 = (f1 / law.F0) ** (law.alpha + 1), (f2 / law.F0) ** (law.alpha + 1)
    return law.gamma / H_N0 * ((u1 - u2) * brute_sum(0, n1, law.beta) + u2 * brute_sum(0, n1 + n2, law.beta))


def test_varandas_two_level_sequence_both_orders():
    law = varandas()
    f1, n1, f2, n2 = 120e3, 3000, 70e3, 5000  # on levels (1 kN)
    forces = [[f1], [f2]]
    heavy, state = step(law, forces, [n1, 0])
    light, _ = step(law, forces, [0, n2], state)
    light_first, state = step(law, forces, [0, n2])
    heavy_after, _ = step(law, forces, [n1, 0], state)
    # 1e-10: the closed forms use term-by-term sums, the law Euler-Maclaurin ones
    assert heavy[0] == pytest.approx(closed_form(law, f1, n1), rel=1e-10)
    assert light_first[0] == pytest.approx(closed_form(law, f2, n2), rel=1e-10)
    both = two_level(law, f1, n1, f2, n2)
    assert heavy[0] + light[0] == pytest.approx(both, rel=1e-10)
    assert light_first[0] + heavy_after[0] == pytest.approx(both, rel=1e-10)
    # the memory: the light cycles after the heavy ones settle less than on a fresh track, and
    # the heavy cycles after light ones less than on a fresh track
    assert light[0] < 0.9 * light_first[0]
    assert heavy_after[0] < heavy[0]
    # both types in one step (interleaved): the same final total
    mixed, _ = step(law, forces, [n1, n2])
    assert mixed[0] == pytest.approx(both, rel=1e-10)


def test_varandas_level_convergence():
    # light cycles first, then heavy ones, both amplitudes off the levels: the discrete model
    # remembers the light amplitude as the top of its interval, the error is exactly
    # (gamma/zeta) (u(top) - u(F2)) [H(N1 + N2) - H(N1) - H(N2)] and falls with the spacing
    f1, n1, f2, n2 = 120_700.0, 2000, 50_000 + 1000 / 3, 3000
    errors, spacing = [], []
    for levels in (75, 150, 300, 600, 1200):
        law = varandas(levels=levels)
        light, state = step(law, [[f1], [f2]], [0, n2])
        heavy, _ = step(law, [[f1], [f2]], [n1, 0], state)
        err = light[0] + heavy[0] - two_level(law, f1, n1, f2, n2)
        dfl = law.max_force / levels
        top = math.ceil(f2 / dfl) * dfl
        u = lambda f: (f / law.F0) ** (law.alpha + 1)  # noqa: E731, B023
        hs = [brute_sum(0, n, law.beta) for n in (n1 + n2, n1, n2)]
        predicted = law.gamma / H_N0 * (u(top) - u(f2)) * (hs[0] - hs[1] - hs[2])
        # the error itself is ~1e-5 of the settlement: 1e-6 relative on it is ~1e-11 on the sums
        assert err == pytest.approx(predicted, rel=1e-6), levels
        errors.append(abs(err))
        spacing.append(dfl)
    # first order in the level spacing: the error is below (u(F2 + df) - u(F2)) |...| and the
    # log-log slope of a fit is 1 (the position of F2 in its interval varies, hence +-0.35)
    slope = np.polyfit(np.log(spacing), np.log(errors), 1)[0]
    assert 0.65 < slope < 1.35
    assert errors[-1] < errors[0] / 8


# ---------------------------------------------------------------------------------------------
# the incremental interface, every law


LAWS = {
    "varandas": lambda: varandas(),
    "li_selig": lambda: li_selig(),
    "sato": lambda: sato(),
    "shenton": lambda: shenton(),
}


@pytest.mark.parametrize("name", LAWS)
def test_increment_split_invariance(name):
    law = LAWS[name]()
    forces = RNG.uniform(5e3, 250e3, size=(3, 6))
    forces[1, 2] = 0.0  # no load at one sleeper
    cycles = np.array([1200.0, 333.3, 0.0])
    # from a fresh track and from one with traffic already
    for start in (law.initial_state(6), step(law, forces[::-1], [5000, 10, 7])[1]):
        one, after_one = law.increment(start, forces, cycles)
        first, mid = law.increment(start, forces, 0.3 * cycles)
        second, after_two = law.increment(mid, forces, 0.7 * cycles)
        # the two steps telescope: the same result up to the rounding of the sums (1e-12)
        np.testing.assert_allclose(first + second, one, rtol=1e-12, atol=0)
        for key in after_one:
            np.testing.assert_allclose(after_two[key], after_one[key], rtol=1e-12)
    # the state passed in is left as it was
    state = law.initial_state(6)
    law.increment(state, forces, cycles)
    assert all(np.all(v == 0) for v in state.values())


@pytest.mark.parametrize("name", LAWS)
def test_accumulate_over_days_is_the_sum_of_increments(name):
    law = LAWS[name]()
    forces = np.round(RNG.uniform(10e3, 200e3, size=(2, 4)), -3)  # on Varandas' 1 kN levels
    per_day = RNG.integers(0, 400, size=(5, 2)).astype(float)
    peak = xr.DataArray(
        forces,
        dims=("traffic", "sleeper"),
        coords={
            "traffic": ["ice", "freight"],
            "sleeper": [3, 4, 5, 6],
            "x": ("sleeper", [1.8, 2.4, 3.0, 3.6]),
        },
    )
    cyc = xr.DataArray(
        per_day, dims=("day", "traffic"), coords={"day": np.arange(1, 6), "traffic": ["ice", "freight"]}
    )
    s = accumulate(law, peak, cyc)
    assert s.dims == ("day", "sleeper") and list(s["day"].values) == [1, 2, 3, 4, 5]
    assert list(s["sleeper"].values) == [3, 4, 5, 6] and list(s["x"].values) == [1.8, 2.4, 3.0, 3.6]
    state, total, want = law.initial_state(4), np.zeros(4), []
    for counts in per_day:
        ds, state = law.increment(state, forces, counts)
        total = total + ds
        want.append(total)
    np.testing.assert_allclose(s.values, np.array(want), rtol=1e-14)  # the same operations
    # the traffic labels, not the order, pair the counts with the forces; (traffic, day) works
    s2 = accumulate(law, peak, cyc.isel(traffic=[1, 0]).transpose("traffic", "day"))
    np.testing.assert_allclose(s2.values, s.values, rtol=1e-14)
    # all days in one step: the same for the laws whose total does not depend on the order of
    # the cycles (Varandas with forces on levels, Li & Selig); not for time hardening
    total_once = accumulate(law, peak, cyc.sum("day"))
    assert total_once.dims == ("sleeper",)
    if name in ("varandas", "li_selig"):
        np.testing.assert_allclose(total_once.values, s.values[-1], rtol=1e-12)


@pytest.mark.parametrize("name", LAWS)
def test_zero_cycles_contribute_nothing(name):
    law = LAWS[name]()
    peak = xr.DataArray([[80e3, 120e3], [250e3, 20e3]], dims=("traffic", "sleeper"))
    one = accumulate(law, peak.isel(traffic=[0]), [1e5])
    both = accumulate(law, peak, [1e5, 0])
    np.testing.assert_allclose(both.values, one.values, rtol=1e-14)
    np.testing.assert_array_equal(accumulate(law, peak, 0).values, 0.0)


@pytest.mark.parametrize("name", LAWS)
def test_monotone_in_force_and_cycles(name):
    law = LAWS[name]()
    forces = np.linspace(10e3, 290e3, 15)
    s = accumulate(law, xr.DataArray(forces[None, :], dims=("traffic", "sleeper")), 1e5).values
    assert np.all(np.diff(s) > 0)
    per_day = xr.DataArray(np.full((30, 1), 2000.0), dims=("day", "traffic"))
    s = accumulate(law, xr.DataArray([[60e3]], dims=("traffic", "sleeper")), per_day).values[:, 0]
    assert np.all(np.diff(s) > 0)


# ---------------------------------------------------------------------------------------------
# Li & Selig (1996), Sato (1995), Shenton (1985) against their closed forms


def li_selig_closed_form(law, force, n):
    dz = law.thickness / law.sublayers
    z = law.depth + dz * (np.arange(law.sublayers) + 0.5)
    sigma = force / ((law.support_width + z) * (law.support_length + z))  # 2:1 spreading
    return np.sum(dz * law.a / 100 * (sigma / law.compressive_strength) ** law.m * n**law.b)


def test_li_selig_constant_load_and_soil_classes():
    for soil, (a, b, m) in {"CH": (1.2, 0.18, 2.4), "CL": (1.1, 0.16, 2.0), "MH": (0.84, 0.13, 2.0)}.items():
        law = li_selig(soil)
        assert (law.a, law.b, law.m) == (a, b, m)
        for force, n in ((30e3, 1), (80e3, 1e3), (150e3, 2.5e6)):
            ds, _ = step(law, [[force]], [n])
            # N^b computed as (r^(m/b) N)^b: a few roundings, 1e-12
            assert ds[0] == pytest.approx(li_selig_closed_form(law, force, n), rel=1e-12)
    law = li_selig("ML", depth=0.0, sublayers=1, thickness=0.5)
    assert law.support_area == pytest.approx(0.26 * 0.9)
    # hand value: one sublayer at z = 0.25 m, sigma = F / ((0.26 + 0.25)(0.9 + 0.25)), N = 1e4
    sigma = 60e3 / (0.51 * 1.15)
    want = 0.5 * 0.64 / 100 * (sigma / 100e3) ** 1.7 * 1e4**0.10
    assert step(law, [[60e3]], [1e4])[0][0] == pytest.approx(want, rel=1e-12)


def test_li_selig_strain_hardening_two_levels():
    law = li_selig("CH")
    f1, n1, f2, n2 = 150e3, 4000, 60e3, 1e5
    a, first = step(law, [[f1], [f2]], [n1, 0])
    b, _ = step(law, [[f1], [f2]], [0, n2], first)
    c, first = step(law, [[f1], [f2]], [0, n2])
    d, _ = step(law, [[f1], [f2]], [n1, 0], first)
    # equivalent cycles X = r1^(m/b) N1 + r2^(m/b) N2 per sublayer, eps = a X^b: both orders
    dz = law.thickness / law.sublayers
    z = law.depth + dz * (np.arange(law.sublayers) + 0.5)
    r = lambda f: f / ((0.26 + z) * (0.9 + z)) / law.compressive_strength  # noqa: E731
    x = r(f1) ** (law.m / law.b) * n1 + r(f2) ** (law.m / law.b) * n2
    want = np.sum(dz * law.a / 100 * x**law.b)
    assert a[0] + b[0] == pytest.approx(want, rel=1e-12)
    assert c[0] + d[0] == pytest.approx(want, rel=1e-12)
    assert b[0] < li_selig_closed_form(law, f2, n2)  # after the heavy load the light one adds less


def test_sato_and_shenton_constant_load():
    law = sato()
    for force, n in ((25e3, 10), (50e3, 1e5), (140e3, 3e7)):
        want = (force / 50e3) * (3e-3 * (1 - math.exp(-1e-5 * n)) + 1e-9 * n)
        assert step(law, [[force]], [n])[0][0] == pytest.approx(want, rel=1e-13)  # a few roundings
    law = sato(load_exponent=2.0, gamma=1e-3, alpha=1e-4, beta=0.0)
    assert step(law, [[100e3]], [1e4])[0][0] == pytest.approx(4 * 1e-3 * (1 - math.exp(-1.0)), rel=1e-13)
    law = shenton()
    for force, n in ((25e3, 10), (50e3, 1e6), (140e3, 3e7)):
        want = (force / 50e3) * (3e-4 * n**0.2 + 5e-9 * n)
        assert step(law, [[force]], [n])[0][0] == pytest.approx(want, rel=1e-13)


@pytest.mark.parametrize("name", ["sato", "shenton"])
def test_time_hardening_two_levels(name):
    law = LAWS[name]()
    f1, n1, f2, n2 = 120e3, 2e5, 40e3, 5e5
    shape = {
        "sato": lambda n: 3e-3 * (1 - math.exp(-1e-5 * n)) + 1e-9 * n,
        "shenton": lambda n: 3e-4 * n**0.2 + 5e-9 * n,
    }[name]
    g1, g2 = f1 / 50e3, f2 / 50e3
    a, state = step(law, [[f1], [f2]], [n1, 0])
    b, _ = step(law, [[f1], [f2]], [0, n2], state)
    # time hardening: the second load continues the shape from the count of all passes
    assert a[0] + b[0] == pytest.approx(g1 * shape(n1) + g2 * (shape(n1 + n2) - shape(n1)), rel=1e-12)
    mixed, _ = step(law, [[f1], [f2]], [n1, n2])  # interleaved: the mean load factor
    assert mixed[0] == pytest.approx((n1 * g1 + n2 * g2) / (n1 + n2) * shape(n1 + n2), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# the laws as objects, and their defaults in data/


def test_laws_are_frozen_and_say_their_sources():
    for name, make in LAWS.items():
        law = make()
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(law, dataclasses.fields(law)[0].name, 1.0)
        assert len(law.source) > 60 and ("(19" in law.source or "(20" in law.source)
        assert "not" in law.verified.lower() and "checked" in law.verified.lower()
        for field in dataclasses.fields(law):  # every parameter documented with its unit
            assert f"{field.name} : " in type(law).__doc__ and "[" in type(law).__doc__, (name, field.name)
    assert "10.1177/0954409712471610" in varandas().source


def test_defaults_come_from_the_toml_with_units():
    defaults = st._defaults()
    assert defaults["varandas"]["gamma"] == 0.01 and defaults["li_selig"]["classes"]["ML"]["m"] == 1.7
    import tomllib

    raw = tomllib.loads(settlement_inputs._laws_file().read_text(encoding="utf-8"))

    def entries(tab, path=""):
        for k, v in tab.items():
            if isinstance(v, dict) and "value" in v:
                yield path + k, v
            elif isinstance(v, dict):
                yield from entries(v, f"{path}{k}.")

    found = list(entries(raw))
    assert len(found) == 7 + 7 + 12 + 5 + 5
    for key, entry in found:
        assert entry["unit"] in ("m", "N", "1", "Pa", "m^2") and entry["source"].strip(), key
    assert sato().gamma == defaults["sato"]["gamma"] and shenton().K2 == defaults["shenton"]["K2"]


def test_a_wrong_unit_in_the_toml_is_refused(tmp_path):
    text = settlement_inputs._laws_file().read_text(encoding="utf-8")
    bad = tmp_path / "laws.toml"
    bad.write_text(text.replace('gamma = { value = 0.01, unit = "m"', 'gamma = { value = 10, unit = "mm"'))
    with pytest.raises(ValueError, match=r"\[varandas\] gamma has unit 'mm'; railbook reads it in 'm'"):
        st._defaults(str(bad))
    bad.write_text(text.replace("[shenton]", "[shentonx]"))
    with pytest.raises(ValueError, match=r"\[shenton\] is missing"):
        st._defaults(str(bad))


# ---------------------------------------------------------------------------------------------
# bad input


BAD_ARGUMENTS = [
    (varandas, "alpha", -1, "a finite number > 0"),
    (varandas, "alpha", float("nan"), "a finite number > 0"),
    (varandas, "beta", 0, "a finite number > 0"),
    (varandas, "gamma", -0.01, r"a finite number > 0 \[m\]"),
    (varandas, "N0", 1.5, "a whole number >= 1"),
    (varandas, "N0", 0, "a whole number >= 1"),
    (varandas, "F0", float("inf"), r"a finite number > 0 \[N\]"),
    (varandas, "levels", 2.5, "a whole number >= 1"),
    (varandas, "max_force", -3e5, r"a finite number > 0 \[N\]"),
    (varandas, "alpha", True, "a finite number > 0"),
    (varandas, "alpha", 1e300, "a finite number > 0 and <= 10"),
    (varandas, "beta", 1e6, "a finite number > 0 and <= 10"),  # its power sums' cost grows with beta
    (varandas, "levels", 10**12, "a whole number >= 1 and <= 100000"),
    (li_selig, "sublayers", 1e300, "a whole number >= 1 and <= 100000"),
    (varandas, "beta", "0.8", "a finite number > 0"),
    (li_selig, "soil", "SW", "one of CH, CL, MH, ML"),
    (li_selig, "a", -1.0, "a finite number > 0"),
    (li_selig, "b", 0.0, "a finite number > 0"),
    (li_selig, "m", float("nan"), "a finite number > 0"),
    (li_selig, "compressive_strength", 0, r"a finite number > 0 \[Pa\]"),
    (li_selig, "depth", -0.1, r"a finite number >= 0 \[m\]"),
    (li_selig, "thickness", 0, r"a finite number > 0 \[m\]"),
    (li_selig, "sublayers", 0, "a whole number >= 1"),
    (li_selig, "support_width", -0.26, r"a finite number > 0 \[m\]"),
    (li_selig, "support_length", 0.0, r"a finite number > 0 \[m\]"),
    (sato, "gamma", -1e-3, r"a finite number >= 0 \[m\]"),
    (sato, "alpha", 0, "a finite number > 0"),
    (sato, "beta", -1e-9, r"a finite number >= 0 \[m\]"),
    (sato, "reference_force", 0, r"a finite number > 0 \[N\]"),
    (sato, "load_exponent", -1, "a finite number >= 0"),
    (shenton, "K1", -3e-4, r"a finite number >= 0 \[m\]"),
    (shenton, "K2", float("nan"), r"a finite number >= 0 \[m\]"),
    (shenton, "power", 1.5, "a finite number > 0 and <= 1"),
    (shenton, "reference_force", -5e4, r"a finite number > 0 \[N\]"),
    (shenton, "load_exponent", float("inf"), "a finite number >= 0"),
]


@pytest.mark.parametrize(("factory", "name", "value", "allowed"), BAD_ARGUMENTS)
def test_bad_factory_arguments(factory, name, value, allowed):
    with pytest.raises(ValueError, match=rf"^{name} = .* is not allowed; it must be {allowed}"):
        factory(**{name: value})


def test_the_message_form_and_unknown_arguments():
    with pytest.raises(ValueError) as info:
        varandas(alpha=-1)
    assert str(info.value) == "alpha = -1 is not allowed; it must be a finite number > 0 and <= 10"
    with pytest.raises(TypeError, match="delta"):
        varandas(delta=1.0)
    with pytest.raises(TypeError, match="law = "):
        accumulate("varandas", xr.DataArray([[1.0]], dims=("traffic", "sleeper")), 1)


def test_bad_forces_and_cycles_in_accumulate():
    law = varandas()
    peak = xr.DataArray(
        [[50e3, 60e3, 70e3], [80e3, 90e3, 100e3]],
        dims=("traffic", "sleeper"),
        coords={"traffic": ["ice", "freight"], "sleeper": [10, 11, 12]},
    )
    bad = peak.copy()
    bad.loc["freight", 12] = np.nan
    with pytest.raises(
        ValueError, match=r"^peak_force = nan at \(traffic='freight', sleeper=12\) is not allowed"
    ):
        accumulate(law, bad, 100)
    bad = peak.copy()
    bad.loc["ice", 11] = -5.0
    with pytest.raises(ValueError, match=r"peak_force = -5.0 at \(traffic='ice', sleeper=11\).*>= 0 \[N\]"):
        accumulate(law, bad, 100)
    with pytest.raises(
        ValueError, match=r"peak_force = 400000.0 at \(traffic='ice', sleeper=10\).*max_force"
    ):
        accumulate(law, peak.where(peak != 50e3, 400e3), 100)
    with pytest.raises(ValueError, match=r"^peak_force = .*dims \(traffic, sleeper\)"):
        accumulate(law, peak.rename(sleeper="node"), 100)
    with pytest.raises(ValueError, match=r"^peak_force = .*DataArray"):
        accumulate(law, peak.values, 100)
    with pytest.raises(ValueError, match=r"^cycles = -1.0 at \(traffic='freight'\) is not allowed"):
        accumulate(law, peak, [10, -1])
    per_day = xr.DataArray([[1.0, 2.0], [3.0, -4.0]], dims=("day", "traffic"), coords={"day": [7, 8]})
    with pytest.raises(ValueError, match=r"^cycles = -4.0 at \(day=8, traffic='freight'\)"):
        accumulate(law, peak, per_day)
    with pytest.raises(ValueError, match=r"^cycles = nan at \(traffic='ice'\)"):
        accumulate(law, peak, [np.nan, 1])
    with pytest.raises(ValueError, match=r"^cycles = .*one count per traffic type \(2\)"):
        accumulate(law, peak, [1, 2, 3])
    with pytest.raises(ValueError, match=r"^cycles = .*DataArray \(day, traffic\)"):
        accumulate(law, peak, np.ones((3, 2)))
    with pytest.raises(ValueError, match=r"^cycles = .*dims \(traffic\) or \(day, traffic\)"):
        accumulate(law, peak, xr.DataArray([[1.0, 2.0]], dims=("week", "traffic")))
    with pytest.raises(ValueError, match=r"^cycles = .*counts for \['freight'\]"):
        accumulate(law, peak, xr.DataArray([1.0], dims=("traffic",), coords={"traffic": ["ice"]}))


@pytest.mark.parametrize("name", LAWS)
def test_bad_input_to_increment(name):
    law = LAWS[name]()
    state = law.initial_state(3)
    with pytest.raises(ValueError, match=r"^forces = .*shape \(n_traffic, 3\)"):
        law.increment(state, np.ones((2, 4)), [1, 1])
    with pytest.raises(ValueError, match=r"^forces = nan at \(traffic=1, sleeper=2\)"):
        law.increment(state, [[1.0, 2.0, 3.0], [1.0, 2.0, np.nan]], [1, 1])
    with pytest.raises(ValueError, match=r"^cycles = -2.0 at \(traffic=0\)"):
        law.increment(state, np.ones((2, 3)), [-2, 1])
    with pytest.raises(ValueError, match=r"^cycles = .*2 counts"):
        law.increment(state, np.ones((2, 3)), [1])
    with pytest.raises(ValueError, match=r"^state = "):
        law.increment({"x": np.zeros(3)}, np.ones((1, 3)), [1])
    with pytest.raises(ValueError, match=r"^n_sleepers = 0 is not allowed"):
        law.initial_state(0)


def test_bad_arrays_labels_and_overflow_in_accumulate():
    law = varandas()
    peak = xr.DataArray(
        [[60e3, 80e3, 100e3], [40e3, 50e3, 70e3]], dims=("traffic", "sleeper"), coords={"traffic": ["a", "b"]}
    )
    real = "a real number or an array of them"
    for cycles in ("1e6", True, None, ["1e6", "2"], [1.0, None], np.array([True, False]), 1e6 + 0j):
        with pytest.raises(ValueError, match=rf"^cycles = .* is not allowed; it must be {real}"):
            accumulate(law, peak, cycles)
    for forces in (peak.astype(bool), peak.astype(str)):
        with pytest.raises(ValueError, match="^peak_force = .* is not allowed"):
            accumulate(law, forces, 1e6)
    with pytest.raises(ValueError, match=r"^peak_force = <traffic \['a', 'a'\]>.*distinct"):
        accumulate(law, peak.assign_coords(traffic=["a", "a"]), 1e6)
    wide = xr.DataArray([1.0, 2.0, 3.0], dims="traffic", coords={"traffic": ["a", "b", "c"]})
    with pytest.raises(ValueError, match=r"^cycles = .*and no others"):
        accumulate(law, peak, wide)
    with pytest.raises(ValueError, match=r"^cycles = .*distinct"):
        accumulate(law, peak, wide.assign_coords(traffic=["a", "b", "b"]))
    with pytest.raises(ValueError, match="^peak_force = <DataArray of shape \\(0, 3\\)>"):
        accumulate(law, peak.isel(traffic=slice(0, 0)), 1e6)
    # parameters that overflow under these forces: refused, not NaN or inf
    with np.errstate(all="ignore"):
        for p, cycles in ((varandas(F0=1e-300), 1e6), (sato(reference_force=1e-300), 1e6), (sato(), 1e308)):
            with pytest.raises(ValueError, match=rf"^the law {type(p).__name__}\(.*non-finite|overflow"):
                accumulate(p, peak, cycles)
    # a law's state: counts of cycles, never negative
    state = law.initial_state(3)
    with pytest.raises(ValueError, match=r"^state\['counts'\] = .*counts >= 0"):
        law.increment({"counts": state["counts"] - 1.0}, peak.values, [1.0, 1.0])
