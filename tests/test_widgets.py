"""The explorer's logic, without a browser: set widget values, assert on results and figure."""

import numpy as np
import pytest

pytest.importorskip("ipywidgets")
import matplotlib

matplotlib.use("Agg")

import railbook as rb
from railbook.widgets import Explorer


@pytest.fixture(scope="module")
def ex():
    e = Explorer(track="ballast", speed=300.0, profile="D1")
    e.update()
    return e


def test_first_passage_and_figure(ex):
    ref = rb.daf(rb.simulate(track="ballast", speed=300.0, profile="D1"))
    assert float(ex.daf.daf_contact) == pytest.approx(float(ref.daf_contact), rel=1e-12)
    x, y = ex.axes[0].lines[0].get_data()
    assert np.allclose(y, ex.result.contact_force.isel(wheel=0).values / 1e3)
    assert len(ex.axes[1].lines) == 13
    assert "DAF contact" in ex.status.value


def test_sliders_recompute(ex):
    ex.speed.value = 250.0
    assert ex.result.attrs["speed"] == 250.0
    ex.pad.value = 200.0
    assert ex.result.attrs["track.pad_stiffness"] == pytest.approx(200e6)
    ex.contact.value = "hertz"
    assert ex.result.attrs["contact"] == "hertz"
    ex.model.value = "bogie"
    assert ex.result.sizes["wheel"] == 2
    ex.track.value = "rheda2000"
    assert ex.result.attrs["track"] == "rheda2000" and ex.pad.value == pytest.approx(40.0)


def test_repeated_settings_come_from_the_cache(ex):
    ex.speed.value = 320.0
    first = ex.result
    ex.speed.value = 330.0
    ex.speed.value = 320.0
    assert ex.result is first


def test_bad_file_reported_not_raised(ex, tmp_path):
    before = ex.result
    ex.track_file.value = str(tmp_path / "missing.toml")
    assert "does not exist" in ex.status.value and ex.result is before
    ex.track_file.value = ""


def test_daf_against_speed(ex):
    sw = ex.sweep_speeds([250.0, 300.0])
    assert list(sw.speed.values) == [250.0, 300.0]
    assert len(ex.axes[2].lines) == 3
    assert np.allclose(ex.axes[2].lines[0].get_data()[1], sw.daf_contact.values)
