"""Sweeps: labels, cache and resume (after SIGKILL), corrupted files, executors, files, CLI."""

import concurrent.futures as cf
import dataclasses
import importlib
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import railbook as rb

sweep_mod = importlib.import_module("railbook.engine")  # where the cases run

SMALL = dict(tracks=("ballast", "rheda2000"), profiles=("D1", "smooth"), speeds=(250.0, 350.0), seeds=(1, 2))


@pytest.fixture(scope="module")
def reference():
    return rb.sweep(**SMALL, jobs=1)


def _count_runs(monkeypatch):
    calls = []
    real = sweep_mod.run_group

    def counting(cases):
        calls.extend((case.track.name, case.profile, case.speed, case.seed) for case in cases)
        return real(cases)

    monkeypatch.setattr(sweep_mod, "run_group", counting)
    return calls


def test_labels_and_values(reference):
    ds = reference
    # the grid's dims, and wheel and sleeper for the per-wheel DAFs and the pad envelope
    assert dict(ds.sizes) == {
        "track": 2,
        "profile": 2,
        "speed": 2,
        "realization": 2,
        "wheel": 1,
        "sleeper": 151,
    }
    assert list(ds.realization.values) == [1, 2] and ds.speed.attrs["units"] == "km/h"
    # the options no dimension varies, as given (a window, a run-in: no coordinate says them)
    assert ds.attrs["option.window"] == "auto" and ds.attrs["option.run_in"] == "auto"
    assert ds.attrs["option.steps_per_period"] == 10 and ds.attrs["option.element_correction"] == "True"
    assert "option.contact" not in ds.attrs and ds.attrs["contact"] == "linear"
    for k in (
        "daf_contact",
        "daf_pad",
        "daf_primary",
        "max_contact_force",
        "min_contact_force",
        "max_pad_force",
        "max_primary_suspension_force",
        "contact_loss_time",
        "speed_of_max_daf_contact",
    ):
        assert "units" in ds[k].attrs and "long_name" in ds[k].attrs
    one = rb.daf(rb.simulate(track="rheda2000", profile="D1", speed=350.0, seed=2))
    assert float(
        ds.daf_contact.sel(track="rheda2000", profile="D1", speed=350.0, realization=2)
    ) == pytest.approx(float(one.daf_contact), rel=1e-12)
    # smooth: every seed is the same rail
    sm = ds.daf_contact.sel(profile="smooth")
    assert np.allclose(sm.isel(realization=0), sm.isel(realization=1))


def test_cache_resume_and_changed_parameter(tmp_path, monkeypatch, reference):
    calls = _count_runs(monkeypatch)
    a = rb.sweep(**SMALL, cache=tmp_path, jobs=1)
    # 8 D1 cases, and 4 smooth ones: a smooth rail is the same for every seed, computed once
    assert len(calls) == 12 and len(list(tmp_path.glob("*.json"))) == 12
    xr.testing.assert_identical(a, reference)
    calls.clear()
    b = rb.sweep(**SMALL, cache=tmp_path, jobs=1)
    assert calls == []
    xr.testing.assert_identical(a, b)
    # a stiffer pad on Rheda recomputes exactly the 6 Rheda cases
    rheda = dataclasses.replace(rb.load_track("rheda2000"), pad_stiffness=60e6)
    c = rb.sweep(**{**SMALL, "tracks": ("ballast", rheda)}, cache=tmp_path, jobs=1)
    assert len(calls) == 6 and {k[0] for k in calls} == {"rheda2000"}
    xr.testing.assert_equal(c.sel(track="ballast"), a.sel(track="ballast"))  # attrs record the new pad


def test_corrupted_cache_file_is_recomputed(tmp_path, monkeypatch, reference):
    rb.sweep(**SMALL, cache=tmp_path, jobs=1)
    files = sorted(tmp_path.glob("*.json"))
    files[0].write_text(files[0].read_text()[:40])  # truncated
    rec = json.loads(files[1].read_text())
    rec["values"]["daf_contact"] = 9.99  # a silent wrong number
    files[1].write_text(json.dumps(rec))
    files[2].write_bytes(b"\x00\xff garbage")
    calls = _count_runs(monkeypatch)
    with pytest.warns(RuntimeWarning, match="corrupted"):
        ds = rb.sweep(**SMALL, cache=tmp_path, jobs=1)
    assert len(calls) == 3
    xr.testing.assert_identical(ds, reference)


def test_killed_sweep_resumes(tmp_path, monkeypatch, reference):
    cache = tmp_path / "cache"
    cmd = [
        sys.executable,
        "-m",
        "railbook.cli",
        "sweep",
        "--tracks",
        "ballast",
        "rheda2000",
        "--profiles",
        "D1",
        "smooth",
        "--speeds",
        "250",
        "350",
        "--seeds",
        "1",
        "2",
        "--cache",
        str(cache),
        "--jobs",
        "1",
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.time()
    while len(list(cache.glob("*.json"))) < 3 and time.time() - t0 < 120:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = len(list(cache.glob("*.json")))
    assert 3 <= done < 12, "the sweep was to be killed half-way"
    for f in cache.glob("*.json"):  # whatever was written is whole
        json.loads(f.read_text())
    calls = _count_runs(monkeypatch)
    ds = rb.sweep(**SMALL, cache=cache, jobs=1)
    assert len(calls) == 12 - done
    xr.testing.assert_identical(ds, reference)


def test_every_executor_gives_the_same_numbers(reference):
    with cf.ThreadPoolExecutor(2) as ex:
        xr.testing.assert_identical(rb.sweep(**SMALL, executor=ex), reference)
    with cf.ProcessPoolExecutor(2) as ex:
        xr.testing.assert_identical(rb.sweep(**SMALL, executor=ex), reference)
    xr.testing.assert_identical(rb.sweep(**SMALL, jobs=2), reference)


def test_dask_distributed_executor(reference):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        ds = rb.sweep(**SMALL, executor=client.get_executor())
    xr.testing.assert_identical(ds, reference)


def test_netcdf_round_trip(tmp_path, reference):
    p = rb.to_netcdf(reference, tmp_path / "sub" / "sweep.nc")
    back = rb.open_dataset(p)
    xr.testing.assert_identical(back, reference)
    assert not list((tmp_path / "sub").glob("*.tmp"))
    ds = rb.simulate(profile="D1")
    back = rb.open_dataset(rb.to_netcdf(ds, tmp_path / "run.nc"))
    xr.testing.assert_identical(back, ds)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(tracks=("ballast", "ballast")), "track names must be distinct"),
        (dict(profiles=("D4",)), "profiles: profile = 'D4' is not allowed"),
        (dict(speeds=(200.0, 900.0)), "speed = 900.0 km/h is not allowed"),
        (dict(seeds=(1, -2)), "seed = -2 is not allowed"),
        (dict(model="full"), "model = 'full' is not allowed"),
        (dict(speeds=()), r"speeds = \[\] is not allowed"),
        (dict(executor="pool"), "executor = 'pool' is not allowed"),
        (dict(dt=1e-3), r"dt = 0.001 s is not allowed"),
    ],
)
def test_bad_sweep_input(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        rb.sweep(**{**SMALL, **kwargs})


def test_an_executor_with_jobs_or_shut_down_is_refused():
    import concurrent.futures as cf

    with cf.ThreadPoolExecutor(1) as ex:
        with pytest.raises(ValueError, match=r"^jobs = 2 is not allowed; it must be None with an executor"):
            rb.sweep(**SMALL, executor=ex, jobs=2)
    with pytest.raises(
        ValueError, match=r"^executor = .* is not allowed; it must be an executor that takes work"
    ):
        rb.sweep(**SMALL, executor=ex)  # shut down by its with block


def test_cli(tmp_path):
    from railbook.cli import main, parse_speeds

    assert parse_speeds(["200:360:20"]) == [200.0 + 20 * i for i in range(9)]
    assert parse_speeds(["250", "300:320:10"]) == [250.0, 300.0, 310.0, 320.0]
    out = tmp_path / "run.nc"
    assert (
        main(
            [
                "simulate",
                "--track",
                "ballast",
                "--speed",
                "300",
                "--profile",
                "D1",
                "--seed",
                "1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert rb.open_dataset(out).attrs["speed"] == 300.0
    out = tmp_path / "sw.nc"
    assert (
        main(
            [
                "sweep",
                "--tracks",
                "ballast",
                "--profiles",
                "smooth",
                "--speeds",
                "200:300:100",
                "--seeds",
                "1",
                "--jobs",
                "1",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert rb.open_dataset(out).sizes["speed"] == 2
    assert main(["simulate", "--speed", "-3"]) == 2
    assert main(["sweep", "--speeds", "300:200:10"]) == 2
    r = subprocess.run(
        [sys.executable, "-m", "railbook.cli", "simulate", "--contact", "nope"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "invalid choice: 'nope'" in r.stderr


def test_passages_concatenate_to_the_sweep():
    """Labels are coordinates: xr.concat of daf(simulate(...)) along speed and track is the
    matching slice of sweep(), and .sel(speed=...) reads the same on passages concatenated
    along speed as on a sweep (one passage carries its labels as scalar coordinates)."""
    speeds = (250.0, 350.0)
    tracks = ("ballast", "rheda2000")
    sw = rb.sweep(tracks=tracks, profiles=("D1",), speeds=speeds, seeds=(2,), jobs=1)
    runs = [
        xr.concat([rb.daf(rb.simulate(track=t, speed=v, profile="D1", seed=2)) for v in speeds], dim="speed")
        for t in tracks
    ]
    per_wheel_and_along = [
        "daf_contact_per_wheel",
        "daf_primary_per_wheel",
        "daf_pad_along_track",
        "daf_support_along_track",
    ]
    cat = xr.concat(runs, dim="track").drop_vars(["wheel", "x_sleeper", *per_wheel_and_along])
    part = sw.sel(profile="D1", realization=2)[list(cat.data_vars)]
    xr.testing.assert_identical(part.drop_attrs(), cat.drop_attrs())
    ds = rb.simulate(track="ballast", speed=350.0, profile="D1", seed=2)
    assert float(ds.speed) == 350.0 and str(ds.track.values) == "ballast" and int(ds.realization) == 2
    passages = xr.concat(
        [rb.simulate(track="ballast", speed=v, profile="D1", seed=2) for v in speeds],
        "speed",
        join="outer",
        coords="different",
        compat="equals",
    )
    assert float(rb.daf(passages.sel(speed=350.0).dropna("time")).daf_contact) == float(
        sw.daf_contact.sel(track="ballast", speed=350.0, profile="D1", realization=2)
    )


def test_models_and_vehicles_as_dimensions():
    veh = rb.load_vehicle("hs17t")
    heavy = dataclasses.replace(veh, name="heavy", car_body_mass=1.1 * veh.car_body_mass)
    sw = rb.sweep(
        tracks=("ballast",),
        profiles=("D1",),
        speeds=(300.0,),
        seeds=(1,),
        model=["quarter_bogie", "eighth_vehicle"],
        vehicle=[veh, heavy],
        jobs=1,
    )
    assert sw.daf_contact.dims == ("track", "profile", "speed", "realization", "model", "vehicle")
    one = rb.daf(rb.simulate(model="eighth_vehicle", vehicle=heavy, speed=300.0, profile="D1", seed=1))
    assert float(sw.daf_contact.sel(model="eighth_vehicle", vehicle="heavy").squeeze()) == float(
        one.daf_contact
    )
    single = rb.sweep(
        tracks=("ballast",), profiles=("D1",), speeds=(300.0,), seeds=(1,), model="car", cars=2, jobs=1
    )
    assert single.model.ndim == 0 and str(single.model.values) == "car" and int(single.cars) == 2
    with pytest.raises(ValueError, match=r"model = \['car', 'car'\] must be distinct"):
        rb.sweep(tracks=("ballast",), model=["car", "car"])


def test_a_large_grid_shows_its_cases_being_built(monkeypatch, capsys):
    # railbook.engine.Grid: a bar on stderr every GRID_BAR cases (here 2 of 4) when progress is
    # True; nothing when it is False or a callback (which counts the passages only)
    import importlib

    engine = importlib.import_module("railbook.engine")
    sweep_module = importlib.import_module("railbook.sweep")
    monkeypatch.setattr(engine, "GRID_BAR", 2)
    dims = [
        sweep_module._dimension("track", "track", ["ballast"]),
        sweep_module._dimension("seed", "realization", [1, 2, 3, 4, 5]),
    ]
    engine.Grid(dims, {}, progress=True)
    err = capsys.readouterr().err
    assert "building cases" in err and "2/5 " in err and "4/5 " in err and err.count("5/5 ") == 1
    assert err.endswith("\n") and "cached" not in err
    for quiet in (False, lambda *a: None):
        engine.Grid(dims, {}, progress=quiet)
        assert capsys.readouterr().err == ""
