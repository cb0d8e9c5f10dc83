"""Sweeps into one Zarr store (railbook.zarr_store): the same Dataset as in memory, written by
regions, resumed after SIGKILL, a changed parameter, another grid refused, a corrupted chunk
recomputed, dask.distributed, lazily opened, and ``import railbook`` without zarr."""

import dataclasses
import importlib
import signal
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
import xarray as xr

import railbook as rb

pytest.importorskip("zarr")
zs = importlib.import_module("railbook.zarr_store")
engine = importlib.import_module("railbook.engine")

SMALL = dict(tracks=("ballast", "rheda2000"), profiles=("D1", "smooth"), speeds=(250.0, 350.0), seeds=(1, 2))


@pytest.fixture(scope="module")
def reference():
    return rb.sweep(**SMALL, jobs=1)


def _count_runs(monkeypatch):
    calls = []
    real = engine.run_group

    def counting(cases):
        calls.extend((case.track.name, case.profile, case.speed, case.seed) for case in cases)
        return real(cases)

    monkeypatch.setattr(engine, "run_group", counting)
    return calls


def test_store_gives_the_sweep_and_resumes(tmp_path, monkeypatch, reference):
    calls = _count_runs(monkeypatch)
    path = tmp_path / "sweep.zarr"
    a = rb.sweep(**SMALL, store=path, jobs=1)
    assert len(calls) == 12  # the smooth rail once for both seeds
    xr.testing.assert_identical(a, reference)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # zarr format 3's string data type
        back = xr.open_zarr(path, consolidated=False).load()
    xr.testing.assert_identical(back, reference)  # the store alone holds the whole Dataset
    assert "done" not in back and bool(xr.open_zarr(path, group="progress", consolidated=False).done.all())
    calls.clear()
    monkeypatch.setattr(zs, "LAZY_BYTES", 0)  # a large sweep's Dataset: read when used
    again = rb.sweep(**SMALL, store=path, jobs=1)
    assert calls == [] and not again["max_pad_force_along_track"].variable._in_memory
    xr.testing.assert_identical(again.load(), reference)
    # a stiffer pad on Rheda (the same labels): exactly the 6 Rheda cases again
    rheda = dataclasses.replace(rb.load_track("rheda2000"), pad_stiffness=60e6)
    c = rb.sweep(**{**SMALL, "tracks": ("ballast", rheda)}, store=path, jobs=1)
    assert len(calls) == 6 and {k[0] for k in calls} == {"rheda2000"}
    xr.testing.assert_equal(c.sel(track="ballast"), reference.sel(track="ballast"))
    assert not np.allclose(c.daf_pad.sel(track="rheda2000"), reference.daf_pad.sel(track="rheda2000"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        xr.testing.assert_identical(xr.open_zarr(path, consolidated=False).load(), c)  # rewritten with it


def test_small_chunks_and_bounded_memory(tmp_path, monkeypatch, reference):
    # one case per chunk, blocks written out as soon as two are in memory, flushed at every put
    monkeypatch.setattr(zs, "CHUNK_BYTES", 8)
    monkeypatch.setattr(zs, "MAX_BUFFER_BYTES", 1)
    store = zs.ZarrStore(tmp_path / "s.zarr", flush_seconds=0)
    ds = rb.sweep(**SMALL, store=store, jobs=2, group_size=1)
    xr.testing.assert_identical(ds, reference)
    assert store.chunks == (1, 1, 1, 1)


def test_killed_sweep_resumes(tmp_path, monkeypatch, reference):
    path = tmp_path / "s.zarr"
    script = textwrap.dedent(
        f"""
        import sys
        import railbook as rb
        from railbook.zarr_store import ZarrStore

        def show(done, total, cached):
            print(done, flush=True)

        rb.sweep(**{SMALL!r}, store=ZarrStore({str(path)!r}, flush_seconds=0), jobs=1, group_size=1,
                 progress=show)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if int(line) >= 4:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = int(xr.open_zarr(path, group="progress", consolidated=False).done.sum())
    assert 3 <= done < 16, "the sweep was to be killed half-way"
    calls = _count_runs(monkeypatch)
    ds = rb.sweep(**SMALL, store=path, jobs=1)
    assert 0 < len(calls) < 12
    xr.testing.assert_identical(ds, reference)


def test_an_interrupted_rerun_with_a_changed_option_leaves_no_stale_case_done(tmp_path, reference):
    # the whole route in place of moving windows (an option that is no coordinate): every case
    # has another key; interrupted after two, the store holds those two and NaN, never a
    # result of the earlier run marked done
    path = tmp_path / "s.zarr"
    rb.sweep(**SMALL, store=path, jobs=1)

    def stop_after_two(done, total, cached):
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rb.sweep(**SMALL, store=path, jobs=1, group_size=1, window=None, progress=stop_after_two)
    whole = rb.sweep(**SMALL, jobs=1, window=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        back = xr.open_zarr(path, consolidated=False).load()
        done = xr.open_zarr(path, group="progress", consolidated=False).done.values
    assert 2 <= done.sum() < done.size
    # its attrs: this run's options from its start, nothing of the earlier run's
    assert back.attrs["option.window"] == "None" and reference.attrs["option.window"] == "auto"
    assert not [k for k in back.attrs if not k.startswith("option.")]
    daf = back.daf_contact.values
    np.testing.assert_array_equal(daf[done], whole.daf_contact.values[done])
    assert np.isnan(daf[~done]).all() and not np.isin(daf, reference.daf_contact.values[~done]).any()
    xr.testing.assert_identical(rb.sweep(**SMALL, store=path, jobs=1, window=None), whole)


def test_corrupted_chunk_is_recomputed(tmp_path, monkeypatch, reference):
    monkeypatch.setattr(zs, "CHUNK_BYTES", 8)  # a chunk per case
    path = tmp_path / "s.zarr"
    rb.sweep(**SMALL, store=path, jobs=1)
    chunk = path / "daf_contact" / "c" / "1" / "0" / "1" / "0"  # rheda2000, D1, 350 km/h, seed 1
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF  # a bit flip: the CRC-32C catches it
    chunk.write_bytes(bytes(data))
    calls = _count_runs(monkeypatch)
    with pytest.warns(RuntimeWarning, match=r"chunk \(1, 0, 1, 0\) cannot be read"):
        ds = rb.sweep(**SMALL, store=path, jobs=1)
    assert calls == [("rheda2000", "D1", 350.0, 1)]
    xr.testing.assert_identical(ds, reference)


def test_dask_distributed_into_a_store(tmp_path, reference):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        ds = rb.sweep(**SMALL, store=tmp_path / "s.zarr", executor=client.get_executor(), group_size=1)
    xr.testing.assert_identical(ds, reference)


def test_refusals(tmp_path):
    path = tmp_path / "s.zarr"
    one = dict(tracks=("ballast",), profiles=("smooth",), speeds=(300.0,), seeds=(1,))
    rb.sweep(**one, store=path, jobs=1)
    with pytest.raises(ValueError, match="another grid"):
        rb.sweep(**{**one, "speeds": (310.0,)}, store=path, jobs=1)
    with pytest.raises(ValueError, match="give one of them"):
        rb.sweep(**one, store=path, cache=tmp_path / "c", jobs=1)
    (tmp_path / "f.zarr").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        rb.sweep(**one, store=tmp_path / "f.zarr", jobs=1)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "a.txt").write_text("x")
    with pytest.raises(ValueError, match="not a Zarr store"):
        rb.sweep(**one, store=tmp_path / "full", jobs=1)
    with pytest.raises(ValueError, match=r"^cache = .* is not allowed; it is a Zarr store"):
        rb.sweep(**one, cache=path, jobs=1)  # its case files would land among the store's


def test_case_chunks():
    # whole realisations first, as many cases as fit
    assert zs.case_chunks((3, 2, 9, 1000), 8 * 200, 8 * 200 * 500) == (1, 1, 1, 500)
    assert zs.case_chunks((3, 2, 9, 10), 8 * 200, 8 * 200 * 50) == (1, 1, 5, 10)
    assert zs.case_chunks((2, 2), 8, 1) == (1, 1)


def test_import_railbook_does_not_import_zarr():
    code = "import sys, railbook; print('zarr' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
