"""Realisations in lanes (railbook.passage.run_lanes): cases that differ only in their rail,
integrated together with the realisations innermost, give exactly the numbers of the same
passages run one at a time (bit-identical: each lane makes the same operations in the same
order), on a uniform track in the moving window, on the whole route, and on a line with a
hanging sleeper (the unilateral supports' branch of the loop)."""

import numpy as np
import pytest
import xarray as xr

import railbook as rb
from railbook import passage
from railbook.case import make_case


def _same(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)


@pytest.mark.parametrize(
    "kw",
    [
        dict(track="ballast", profile="D2", speed=360.0),
        dict(track="rheda2000", profile="D1", speed=300.0, window=None, run_in=0.0),
        dict(model="car", profile="D2", speed=250.0, x_start=-10.0, x_end=10.0),
    ],
    ids=["window", "whole route", "car"],
)
def test_lanes_equal_passages_one_at_a_time(kw):
    cases = [make_case(**kw, seed=s) for s in (1, 2, 3)]
    together = passage.run_lanes(cases)
    for case, ds in zip(cases, together):
        _same(ds, passage.run(case))
    assert not np.array_equal(together[0].contact_force.values, together[1].contact_force.values)


def test_lanes_on_a_line_with_a_hanging_sleeper():
    line = rb.hanging_sleepers(rb.join_tracks([("ballast", 60.0), ("rheda2000", 60.0)]), x=57.0, gap=1e-3)
    cases = [
        make_case(track=line, profile="D2", speed=300.0, seed=s, x_start=45.0, x_end=70.0) for s in (4, 5)
    ]
    for case, ds in zip(cases, passage.run_lanes(cases)):
        _same(ds, passage.run(case))


def test_lanes_refuse_cases_that_differ_in_more_than_their_rail():
    a = make_case(profile="D2", speed=300.0, seed=1)
    b = make_case(profile="D2", speed=250.0, seed=2)
    with pytest.raises(ValueError, match="lanes must differ only in their rail"):
        passage.run_lanes([a, b])


def test_lane_blocks_are_near_equal_and_small_ones_run_alone():
    from railbook.engine import lane_blocks

    assert lane_blocks(range(10), most=16, least=8) == [list(range(10))]
    assert [len(b) for b in lane_blocks(range(17), most=16, least=8)] == [9, 8]
    assert [len(b) for b in lane_blocks(range(33), most=16, least=8)] == [11, 11, 11]
    assert lane_blocks(range(7), most=16, least=8) == [[i] for i in range(7)]
    assert lane_blocks([], most=16, least=8) == []
    # every index once, in order
    for n in range(0, 60):
        parts = lane_blocks(range(n), most=16, least=8)
        assert [i for p in parts for i in p] == list(range(n))
        assert all(len(p) == 1 or 8 <= len(p) <= 16 for p in parts)


def test_a_sweep_runs_blocks_of_lanes_and_small_ones_alone(monkeypatch):
    # railbook.engine.run_group: realisations in blocks of lane_blocks as lanes, blocks below
    # LANE_MIN one at a time; the records are the same either way (lanes are bit-identical)
    from railbook import engine

    blocks = []
    real = passage.run_lanes

    def counted(cases, *args, **kwargs):
        blocks.append(len(cases))
        return real(cases, *args, **kwargs)

    monkeypatch.setattr(passage, "run_lanes", counted)
    monkeypatch.setattr(engine, "MAX_LANES", 2)
    monkeypatch.setattr(engine, "LANE_MIN", 2)
    kw = dict(model="quarter_bogie", profile="D1", speed=200.0, x_start=-5.0, x_end=5.0, run_in=0.0)
    cases = [make_case(**kw, seed=s) for s in (1, 2, 3, 4, 5)]
    records = engine.run_group(cases)
    assert blocks == [2, 2, 1]
    for case, rec in zip(cases, records):
        assert rec == engine.run_case(case)


def test_more_lanes_than_a_loop_holds_run_in_loops_of_lane_width():
    # railbook.passage.run_lanes: 18 realisations run as 16 + 2 lanes, each as alone
    from railbook import banded

    kw = dict(model="quarter_bogie", profile="D1", speed=200.0, x_start=-5.0, x_end=5.0, run_in=0.0)
    cases = [make_case(**kw, seed=s) for s in range(1, banded.LANE_WIDTH + 3)]
    together = passage.run_lanes(cases)
    assert len(together) == len(cases)
    for case, ds in zip(cases[::8] + cases[-1:], together[::8] + together[-1:]):
        alone = passage.run(case)
        np.testing.assert_array_equal(ds["contact_force"].values, alone["contact_force"].values)
        np.testing.assert_array_equal(
            ds["max_support_force_along_track"].values, alone["max_support_force_along_track"].values
        )


def test_ten_lanes_equal_passages_one_at_a_time():
    # the buffer's loops run over whole vectors (railbook.banded._vectors: 16 lanes for 10);
    # the lanes beyond the tenth hold zeros and change nothing
    kw = dict(model="quarter_bogie", profile="D2", speed=300.0, x_start=-5.0, x_end=5.0, run_in=0.0)
    cases = [make_case(**kw, seed=s) for s in range(1, 11)]
    together = passage.run_lanes(cases)
    for case, ds in zip(cases[::3], together[::3]):
        _same(ds, passage.run(case))


def _scattered(Crow, Ccol, Cval, c4, U, Up, n):
    # the single lane's damping sums (railbook.integration._step_loop): C's entries in
    # coordinate form, scattered one by one into a zeroed right-hand side
    r = np.zeros((n, U.shape[1]))
    for i, j, c in zip(Crow, Ccol, Cval):
        r[i] += (c4 * c) * (U[8 + j] - Up[8 + j])
    return r


@pytest.mark.parametrize("lanes", [2, 7, 10, 16])
@pytest.mark.parametrize("cw", [0, 1, 2, 5])
def test_the_lanes_damping_sums_equal_the_scatter_bit_for_bit(lanes, cw):
    # railbook.banded.free_load_lanes: the rows of (4 / dt) C in band storage, summed row by
    # row over the lanes, against the scatter of its entries (a random canonical banded
    # pattern, absent entries included), and the displacements and their changes loaded
    import scipy.sparse

    from railbook import banded

    rng = np.random.default_rng(cw * 100 + lanes)
    n, c4 = 57, 4.0 / 5e-5
    A = scipy.sparse.random(n, n, density=0.3, random_state=rng, format="csr")
    A = scipy.sparse.csr_matrix(scipy.sparse.triu(scipy.sparse.tril(A, cw), -cw) * 1e3)
    A.sort_indices()
    coo = A.tocoo()
    Cr = banded.band_rows(c4 * A, cw)
    U, Up = (banded.aligned_zeros((n + 2 * banded.PAD, lanes)) for _ in range(2))
    U[banded.PAD : -banded.PAD] = rng.normal(size=(n, lanes))
    Up[banded.PAD : -banded.PAD] = rng.normal(size=(n, lanes))
    B = banded.lanes_buffer(n, lanes)
    banded.free_load_lanes((0,) * cw, Cr, U, Up, B)
    rows = B[banded.PAD : banded.PAD + n]
    x0, w = banded.X_COLUMN, banded.LANE_WIDTH
    np.testing.assert_array_equal(
        rows[:, x0 : x0 + lanes], _scattered(coo.row, coo.col, coo.data, c4, U, Up, n)
    )
    np.testing.assert_array_equal(rows[:, :lanes], U[banded.PAD : -banded.PAD])
    np.testing.assert_array_equal(rows[:, w : w + lanes], (U - Up)[banded.PAD : -banded.PAD])
    # the lanes beyond the given ones, and the padding rows, hold zeros
    assert (
        not rows[:, lanes:w].any() and not rows[:, w + lanes : x0].any() and not rows[:, x0 + lanes :].any()
    )
    assert not B[: banded.PAD].any() and not B[banded.PAD + n :].any()


@pytest.mark.parametrize("shape", [(1,), (5, 3), (599, 16), (3, 117, 10)])
def test_the_lanes_arrays_are_aligned_to_cache_lines(shape):
    from railbook import banded

    a = banded.aligned_zeros(shape)
    assert a.shape == shape and a.flags.c_contiguous and a.ctypes.data % banded.ALIGNMENT == 0
    assert not a.any()
    b = banded.aligned_copy(np.arange(a.size, dtype=float).reshape(shape))
    assert b.ctypes.data % banded.ALIGNMENT == 0 and b.ravel()[-1] == a.size - 1


def test_the_lanes_buffer_refuses_more_lanes_than_it_holds():
    from railbook import banded

    with pytest.raises(ValueError, match="lanes = 17 is not allowed"):
        banded.lanes_buffer(10, banded.LANE_WIDTH + 1)


def test_a_sweep_sends_the_blocks_of_the_same_rails_one_after_another():
    # railbook.engine.schedule: the costliest first, but the blocks of the same seeds at other
    # speeds next to each other (a worker then computes each profile once)
    from railbook import engine

    kw = dict(model="quarter_bogie", profile="D1", x_start=-5.0, x_end=5.0, run_in=0.0)
    groups = [
        [((0,), "k", make_case(**kw, speed=v, seed=s)) for s in seeds]
        for v in (200.0, 300.0, 250.0)
        for seeds in ((1, 2, 3, 4), (5, 6, 7, 8))
    ]
    order = engine.schedule(groups)
    assert sorted(map(id, order)) == sorted(map(id, groups))
    rails = [tuple(c.seed for _, _, c in g) for g in order]
    speeds = [g[0][2].speed for g in order]
    assert rails == [(1, 2, 3, 4)] * 3 + [(5, 6, 7, 8)] * 3
    assert speeds == [200.0, 250.0, 300.0] * 2  # within the same rails the slowest (costliest) first
    # families by their costliest group: one costly group alone goes before many cheap ones
    alone = [((0,), "a", make_case(**kw, speed=100.0, seed=9))]
    cheap = [[((i,), "b", make_case(**kw, speed=360.0, seed=2))] for i in range(4)]
    assert engine.cost(alone[0][2]) > engine.cost(cheap[0][0][2]) * 3 / 2
    assert sum(engine.cost(g[0][2]) for g in cheap) > engine.cost(alone[0][2])
    assert engine.schedule(cheap + [alone])[0] is alone
    assert engine.schedule([]) == []


def test_a_worker_takes_a_family_of_the_same_rails_whole_where_there_are_many():
    # railbook.engine.tasks: many families (the same seeds at several speeds) go one family to
    # a task, so that one worker computes their profiles; few families (Table 7: one) go group
    # by group, and so does every group of one case (group_size 1: the finest resume)
    from railbook import engine

    kw = dict(model="quarter_bogie", profile="D1", x_start=-5.0, x_end=5.0, run_in=0.0)
    groups = engine.schedule(
        [
            [((0,), "k", make_case(**kw, speed=v, seed=s)) for s in (2 * f + 1, 2 * f + 2)]
            for v in (200.0, 300.0)
            for f in range(8)
        ]
    )
    work = engine.tasks(groups, 2, 16)
    assert len(work) == 8 and [g for t in work for g in t] == groups  # schedule's order kept
    assert all(len({engine._rails(g) for g in t}) == 1 and len(t) == 2 for t in work)
    assert engine.tasks(groups, 3, 16) == [[g] for g in groups]  # 8 families < 4 x 3 workers
    assert engine.tasks(groups, 2, 1) == [[g] for g in groups]
    assert engine.tasks([], 2, 16) == []
    # a sweep through the pool, whose tasks then are families: the records of one at a time
    sw = dict(tracks=("ballast",), profiles=("D1",), speeds=(250.0, 300.0), seeds=range(1, 17))
    sw |= dict(model="quarter_bogie", x_start=-5.0, x_end=5.0, run_in=0.0)
    todo = [((0,), "k", make_case(**kw, speed=v, seed=s)) for v in (250.0, 300.0) for s in range(1, 17)]
    assert len(engine.tasks(engine.schedule(engine._groups(todo, 2)), 2, 2)) == 8  # its tasks: families
    a = rb.sweep(**sw, jobs=2, group_size=2, progress=False)
    b = rb.sweep(**sw, jobs=1, group_size=1, progress=False)
    xr.testing.assert_identical(a, b)


def test_a_random_profile_is_the_middle_of_its_longer_span():
    # railbook.passage._random_profile slices a longer span it keeps: bit for bit the samples
    # of the length alone (railbook.irregularity), whatever the length
    for band in ("D1", "D2", (0.2, 10.0)):
        for length in (None, 30.0, 119.5, 240.0, 241.0, 406.0, 2048.0):
            x, r = passage._random_profile(band, 7, "claus_schiehlen", length)
            alone = rb.irregularity(band=band, seed=7, length=length)
            np.testing.assert_array_equal(x, alone["x"].values)
            np.testing.assert_array_equal(r, alone.values)
    x, r = passage._random_profile("D2", 7, "claus_schiehlen", 130.0)
    assert not x.flags.writeable and not r.flags.writeable  # shared by the passages of the realisation
    for bad in (3000.0, 0.0, -1.0, float("nan"), "100", True):  # irregularity's refusal, named
        with pytest.raises(ValueError, match="length = .* is not allowed"):
            passage._random_profile("D1", 1, "claus_schiehlen", bad)
