"""The explorer's logic, without a browser: set widget values, assert on results and figures.

Reference values are railbook's own public functions (``simulate``, ``daf``, ``sweep``,
``irregularity(..., std=)``, ``wheel_flat``, ``quality.class_std``), which the explorer must
reproduce exactly (same cases), hand-computed samples (decimation, axis limits, a wheel
flat's depth) and the paper's Table 7 (data/paper).
"""

import base64
import io
import math
import re

import numpy as np
import pytest

pytest.importorskip("ipywidgets")
import matplotlib

matplotlib.use("Agg")

import railbook as rb
from railbook.base.resources import data_dir
from railbook.design import quality
from railbook.explorer.app import (
    DISPLAY_POINTS,
    Explorer,
    display_points,
    figure_digest,
    nice_limits,
    quality_std,
    speed_grid,
)

# the explorer runs exactly the cases simulate() and sweep() run: equal to rounding only
EXACT = 1e-12


@pytest.fixture(scope="module")
def ex(tmp_path_factory):
    e = Explorer(
        track="ballast",
        speed=300.0,
        profile="D1",
        sweep_tracks=("ballast", "rheda2000"),
        sweep_speeds=(300.0, 320.0, 20.0),
        realisations=2,
        cache_dir=tmp_path_factory.mktemp("sweep-cache"),
        jobs=1,
    )
    e.update()
    return e


def data_uri(html_text, mime):
    m = re.search(rf"href='data:{re.escape(mime)};base64,([^']+)'", html_text)
    assert m, html_text[:200]
    return base64.b64decode(m.group(1))


def shown(line):
    x, y = line.get_data()
    return np.asarray(x, float), np.asarray(y, float)


def test_first_passage_and_figure(ex):
    ref = rb.daf(rb.simulate(track="ballast", speed=300.0, profile="D1"))
    assert float(ex.daf.daf_contact) == pytest.approx(float(ref.daf_contact), rel=EXACT)
    ax0, ax1 = ex.passage_figure.axes
    x, y = shown(ax0.lines[0])
    full_x, full_y = (
        ex.result.x_wheel.isel(wheel=0).values,
        ex.result.contact_force.isel(wheel=0).values / 1e3,
    )
    assert len(full_x) > DISPLAY_POINTS >= len(x)  # decimated for display ...
    want_x, want_y = display_points(full_x, full_y)
    assert np.array_equal(x, want_x) and np.array_equal(y, want_y)
    assert y.max() == full_y.max() and y.min() == full_y.min()  # ... keeping the peaks exactly
    assert (x[0], x[-1]) == (full_x[0], full_x[-1]) == ax0.get_xlim()
    assert ax0.lines[1].get_ydata()[0] == pytest.approx(ex.result.attrs["static_contact_force"] / 1e3)
    assert len(ax1.lines) == 13
    # the pad panel: the monitored pads and 2 m more (+-(6 x 0.6 + 2) m on ballast), pad 6 = pad 0
    xp, yp = shown(ax1.lines[6])
    near = np.abs(full_x) <= 5.6
    assert ax1.get_xlim() == pytest.approx((-5.6, 5.6), abs=1e-12)
    want_x, want_y = display_points(full_x[near], ex.result.pad_force.isel(pad=6).values[near] / 1e3)
    assert np.array_equal(xp, want_x) and np.array_equal(yp, want_y)
    assert float(ex.result.pad_force.max()) / 1e3 == max(line.get_ydata().max() for line in ax1.lines)
    assert f"DAF contact {float(ref.daf_contact):.3f}" in ex.status.value
    assert ex.passage_digest == figure_digest(ex.passage_figure) and ex.passage_digest in ex.digest.value
    assert ex.passage_image.value[:8] == b"\x89PNG\r\n\x1a\n"
    assert ex.errors == [] and ex.error.value == ""


def test_every_vehicle_model_is_offered(ex):
    assert list(ex.model.options) == list(rb.MODELS)


def test_numeric_controls_carry_units(ex):
    controls = (ex.speed, ex.pad, ex.seed, ex.cars, ex.flat_length, ex.quality_std)
    for c in (*controls, ex.sweep_range, ex.sweep_step, ex.realisations, ex.progress):
        assert re.search(r"\[[^\]]+\]", c.description), c.description


def test_controls_recompute_and_redraw(ex):
    seen = {ex.passage_digest}
    ex.speed.value = 250.0
    assert ex.result.attrs["speed"] == 250.0
    ex.pad.value = 200.0
    assert ex.result.attrs["track.pad_stiffness"] == pytest.approx(200e6)
    ex.contact.value = "hertz"
    assert ex.result.attrs["contact"] == "hertz"
    ex.seed.value = 2
    assert ex.result.attrs["seed"] == 2
    ex.model.value = "bogie"
    assert ex.result.sizes["wheel"] == 2
    ax0 = ex.passage_figure.axes[0]
    assert len(ax0.lines) == 3  # two wheels and the static force
    # every wheel against its own position
    want = display_points(ex.result.x_wheel.values[1], ex.result.contact_force.values[1] / 1e3)
    assert np.array_equal(shown(ax0.lines[1])[0], want[0])
    ex.profile.value = "D2"
    assert ex.result.attrs["profile"] == "D2"
    ex.track.value = "rheda2000"
    assert ex.result.attrs["track"] == "rheda2000" and ex.pad.value == pytest.approx(40.0)
    assert ex.result.attrs["track.pad_stiffness"] == pytest.approx(40e6)
    for c, v in ((ex.model, "quarter_bogie"), (ex.contact, "linear"), (ex.profile, "D1"), (ex.seed, 1)):
        c.value = v
    ref = rb.daf(rb.simulate(track="rheda2000", speed=250.0, profile="D1", seed=1))
    assert float(ex.daf.daf_pad) == pytest.approx(float(ref.daf_pad), rel=EXACT)
    seen.add(ex.passage_digest)
    assert len(seen) == 2 and ex.errors == []
    ex.track.value = "ballast"
    ex.speed.value = 300.0


def test_repeated_settings_come_from_memory(ex):
    ex.speed.value = 320.0
    first = ex.result
    ex.speed.value = 330.0
    ex.speed.value = 320.0
    assert ex.result is first


def test_track_file_sets_the_pad_slider(ex, tmp_path):
    text = (data_dir() / "tracks" / "ballast.toml").read_text()
    text, n = re.subn(r"pad_stiffness = \{ value = 100e6", "pad_stiffness = { value = 150e6", text)
    assert n == 1
    path = tmp_path / "soft_ballast.toml"
    path.write_text(text.replace('name = "ballast"', 'name = "my_ballast"'))
    ex.track_file.value = str(path)
    assert ex.result.attrs["track"] == "my_ballast"
    assert ex.pad.value == pytest.approx(150.0) and not ex.sweep_file.disabled
    ex.track_file.value = ""
    assert ex.result.attrs["track"] == "ballast" and ex.pad.value == pytest.approx(100.0)
    assert ex.sweep_file.disabled


def test_bad_file_reported_not_raised(ex, tmp_path):
    before = ex.result
    ex.track_file.value = str(tmp_path / "missing.toml")
    assert "does not exist" in ex.status.value and ex.result is before
    assert ex.errors == []
    ex.track_file.value = ""


def test_a_raising_callback_is_shown_in_the_page(tmp_path):
    class Broken(Explorer):
        def draw_passage(self):
            raise RuntimeError("figure broken on purpose")

    b = Broken(cache_dir=tmp_path, jobs=1, speed=300.0)
    b.speed.value = 310.0  # the observer must not raise: the error goes to the page
    assert "RuntimeError" in b.error.value and "figure broken on purpose" in b.error.value
    assert len(b.errors) == 1 and "Traceback" in b.errors[0]


def test_sweep_equals_simulate_and_draws_every_track(ex):
    sw = ex.sweep()
    assert list(sw.track.values) == ["ballast", "rheda2000"] and list(sw.speed.values) == [300.0, 320.0]
    assert list(sw.realization.values) == [1, 2]
    ref = rb.daf(rb.simulate(track="rheda2000", speed=320.0, profile="D1", seed=2))
    for k in ("daf_contact", "daf_pad", "daf_primary"):
        got = float(sw[k].sel(track="rheda2000", speed=320.0, realization=2, profile="D1"))
        assert got == pytest.approx(float(ref[k]), rel=EXACT)
    axes = ex.sweep_figure.axes
    assert len(axes) == 3
    # per track: one line per realisation, then the mean; ballast first
    mean = sw.daf_pad.sel(track="ballast", profile="D1").mean("realization").values
    assert np.allclose(axes[1].lines[2].get_ydata(), mean, rtol=EXACT)
    assert ex.sweep_digest == figure_digest(ex.sweep_figure)
    assert "rb-digest-sweep'>" + ex.sweep_digest in ex.digest.value
    assert f"ballast <b>{float(sw.daf_contact.sel(track='ballast').max()):.3f}</b>" in ex.sweep_status.value
    # the progress counts cases (2 tracks x 2 speeds x 2 realisations), none cached yet
    assert "8/8 cases (0 from the cache)" in ex.progress_text.value


def test_paper_values_where_the_paper_has_them(ex):
    ex.sweep()
    # data/paper/table7.csv, D1: contact 1.33 (ballast), 1.32 (Rheda); pads 1.25, 1.24; no primary
    assert ex.paper_values() == {
        ("daf_contact", "ballast"): 1.33,
        ("daf_pad", "ballast"): 1.25,
        ("daf_contact", "rheda2000"): 1.32,
        ("daf_pad", "rheda2000"): 1.24,
    }
    contact_lines = [tuple(line.get_ydata()) for line in ex.sweep_figure.axes[0].lines]
    assert (1.33,) in contact_lines and (1.32,) in contact_lines  # the paper's squares
    primary_lines = [tuple(line.get_ydata()) for line in ex.sweep_figure.axes[2].lines]
    assert (1.33,) not in primary_lines


def test_no_paper_values_for_another_pad_stiffness(ex):
    ex.sweep_pad.value = "slider"
    ex.pad.value = 60.0
    try:
        sw = ex.sweep()
        assert float(sw.attrs["track[ballast].pad_stiffness"]) == pytest.approx(60e6)
        assert ex.paper_values() == {}
    finally:
        ex.sweep_pad.value = "track"
        ex.pad.value = 100.0


def test_second_sweep_comes_from_the_cache(ex):
    ex.sweep()  # the first here if the tests before it were not run (pytest -k)
    ex.sweep()
    assert "8/8 cases (8 from the cache)" in ex.progress_text.value
    assert ex.progress.value == ex.progress.max == 8
    # 8 cases at the track's k_p, and 8 at 60 kN/mm where the test before it ran
    assert len(list(ex.cache_dir.glob("*.json"))) in (8, 16)


def test_sweep_in_a_thread_can_be_stopped(tmp_path):
    e = Explorer(
        sweep_tracks=("ballast",),
        sweep_speeds=(200.0, 360.0, 20.0),
        realisations=3,
        cache_dir=tmp_path,
        jobs=1,
    )
    th = e.start_sweep()
    assert th is not None and e.sweeping and e.sweep_button.disabled
    e.stop_sweep()
    th.join(120)
    assert not e.sweeping and "stopped" in e.sweep_status.value and e.sweep_result is None
    assert len(list(tmp_path.glob("*.json"))) < 27  # 9 speeds x 3 realisations: not all computed
    assert not e.sweep_button.disabled and e.stop_button.disabled and e.errors == []


def test_sweep_refuses_no_tracks(tmp_path):
    e = Explorer(sweep_tracks=(), cache_dir=tmp_path, jobs=1)
    assert e.start_sweep() is None and "at least one track" in e.sweep_status.value
    with pytest.raises(ValueError, match="at least one track"):
        e.sweep()


def test_exports(ex, tmp_path):
    png = ex.passage_png()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert data_uri(ex.passage_png_link.value, "image/png")[:8] == png[:8]
    assert ex.passage_nc_link.value == ""
    ex.prepare_passage_netcdf()
    path = tmp_path / "passage.nc"
    path.write_bytes(data_uri(ex.passage_nc_link.value, "application/x-netcdf"))
    back = rb.open_dataset(path)
    assert np.array_equal(back.contact_force.values, ex.result.contact_force.values)
    assert f"{ex.result.attrs['speed']:.0f}kmh" in ex.passage_nc_link.value
    ex.sweep()
    ex.prepare_sweep_netcdf()
    path = tmp_path / "sweep.nc"
    path.write_bytes(data_uri(ex.sweep_nc_link.value, "application/x-netcdf"))
    assert np.array_equal(rb.open_dataset(path).daf_contact.values, ex.sweep_result.daf_contact.values)
    assert data_uri(ex.sweep_png_link.value, "image/png") == ex.sweep_png()


def test_speed_grid():
    assert speed_grid(200.0, 360.0, 20.0) == [200.0 + 20.0 * i for i in range(9)]
    assert speed_grid(240, 360, 60) == [240.0, 300.0, 360.0]
    assert speed_grid(200.0, 250.0, 20.0) == [200.0, 220.0, 240.0]  # the last step stops short of 250
    assert speed_grid(np.float64(300.0), np.float64(300.0), np.int64(10)) == [300.0]
    with pytest.raises(ValueError, match=r"speed_max = 200.0 is not allowed; it must be a number in \[300"):
        speed_grid(300.0, 200.0, 20.0)


def test_figure_digest_sees_one_changed_value(ex):
    fig = ex.passage_figure
    d0 = figure_digest(fig)
    assert figure_digest(fig) == d0
    line = fig.axes[1].lines[3]
    original = line.get_ydata().copy()
    y = original.copy()
    y[100] += 1e-9
    line.set_ydata(y)
    assert figure_digest(fig) != d0
    line.set_ydata(original)
    assert figure_digest(fig) == d0


# --- display: decimation, axis limits, redrawing only the curves ---------------------------------
def test_display_points_hand_computed():
    x = np.arange(12.0)
    y = np.array([0, 5, 1, 2, 9, 3, -4, 1, 1, 2, 7, 8], float)
    # n = 6: the two ends, and (6 - 2) // 2 = 2 buckets of 6 samples: [0 5 1 2 9 3] gives its
    # min 0 (x 0) then its max 9 (x 4); [-4 1 1 2 7 8] gives -4 (x 6) then 8 (x 11)
    got_x, got_y = display_points(x, y, 6)
    assert got_x.tolist() == [0, 0, 4, 6, 11, 11] and got_y.tolist() == [0, 0, 9, -4, 8, 8]
    # 7 samples, n = 4: one bucket of all 7: min -4 at x 6 after max 9 at x 4
    got_x, got_y = display_points(x[:7], y[:7], 4)
    assert got_x.tolist() == [0, 4, 6, 6] and got_y.tolist() == [0, 9, -4, -4]
    same = display_points(x[:5], y[:5], 6)  # short curves are drawn as they are
    assert np.array_equal(same[0], x[:5]) and np.array_equal(same[1], y[:5])
    rng = np.random.default_rng(3)
    yy = rng.normal(size=100_001)
    dx, dy = display_points(np.arange(yy.size, dtype=float), yy)
    assert len(dx) <= DISPLAY_POINTS and dy.max() == yy.max() and dy.min() == yy.min()
    assert np.all(np.diff(dx) >= 0) and np.array_equal(yy[dx.astype(int)], dy)  # samples, in order
    with pytest.raises(ValueError, match="must be 1-D of one length"):
        display_points(x, y[:3])


def test_nice_limits_hand_computed():
    # data 80-130 widened by 10 % (75-135): 60 / 6 bins = a step of 10 -> 70, 140
    assert nice_limits(80.0, 130.0) == (70.0, 140.0)
    assert nice_limits(85.0, 125.0, (70.0, 140.0)) == (70.0, 140.0)  # fits, fills 40/70 >= 0.5: kept
    assert nice_limits(100.0, 110.0, (70.0, 140.0)) != (70.0, 140.0)  # fills 10/70: rescaled
    # leaves them: 53-137, 84 / 6 bins = 14 -> the next nice step, 20 -> 40, 140
    assert nice_limits(60.0, 130.0, (70.0, 140.0)) == (40.0, 140.0)
    lo, hi = nice_limits(5.0, 5.0)  # a constant: +-5 %, then the headroom
    assert lo < 5.0 < hi and hi - lo == pytest.approx(0.6)


def test_only_the_curves_are_redrawn_and_the_image_is_the_full_one(ex, tmp_path):
    from PIL import Image

    from railbook.workbook import plots

    kinds = []
    for v in (300.0, 310.0, 320.0, 330.0):
        ex.speed.value = v
        kinds.append(ex.redrawn)
        if not ex.redrawn:
            blitted = ex.passage_png()
            ex.passage_plot.background = None  # the same figure drawn whole: the same image, byte for byte
            ex.draw_passage()
            assert ex.redrawn and ex.passage_png() == blitted
    assert not all(kinds), kinds  # similar passages keep the axes: most updates only draw curves
    assert not any(a.get_animated() for a in ex.passage_plot.dynamic)  # a plain figure between updates
    # savefig (the notebook's plots.save) draws what the page shows: the curves included
    shown = np.asarray(Image.open(io.BytesIO(ex.passage_png())).convert("RGB"), int)
    buf = io.BytesIO()
    ex.passage_figure.savefig(buf, format="png", dpi=ex.passage_figure.dpi)
    saved = np.asarray(Image.open(buf).convert("RGB"), int)
    # the curves cover ~7 % of the pixels; only the drawing order around the spines may differ
    assert shown.shape == saved.shape and (np.abs(shown - saved).sum(-1) > 0).mean() < 0.01
    assert [p.name for p in plots.save(ex.passage_figure, tmp_path, "passage")] == [
        "passage.png",
        "passage.pdf",
    ]
    ex.speed.value = 300.0


# --- the full car, trains, wheel flats, track quality ----------------------------------------------
def test_a_train_of_cars(tmp_path):
    e = Explorer(model="car", cars=2, speed=300.0, cache_dir=tmp_path, jobs=1)
    assert not e.cars.disabled
    e.update()
    ds = e.result
    assert ds.sizes["wheel"] == 8 and ds.attrs["cars"] == 2
    ref = rb.daf(rb.simulate(model="car", cars=2, speed=300.0, profile="D1"))
    assert float(e.daf.daf_contact) == pytest.approx(float(ref.daf_contact), rel=EXACT)
    ax0, ax1, ax2 = e.passage_figure.axes
    assert len(ax0.lines) == 2  # the leading wheel only, and the static load
    assert "leading wheel (2-car train)" in [t.get_text() for t in ax0.get_legend().get_texts()][0]
    want = display_points(ds.x_wheel.values[0], ds.contact_force.values[0] / 1e3)
    assert np.array_equal(shown(ax0.lines[0])[1], want[1])
    # the monitored pads over the whole run: every one of the 8 wheels passes the centre pad
    xc, yc = shown(ax1.lines[6])
    assert (xc[0], xc[-1]) == (ds.x_wheel.values[0, 0], ds.x_wheel.values[0, -1])
    env = ds.max_pad_force_along_track
    assert np.array_equal(shown(ax2.lines[0])[1], env.values / 1e3)  # the envelope, every pad
    assert np.array_equal(shown(ax2.lines[0])[0], env.x_sleeper.values)
    assert f"largest pad force along the track {float(env.max()) / 1e3:.1f} kN" in e.status.value
    assert e.sweep_settings()["cars"] == 2
    e.model.value = "quarter_bogie"  # the slider keeps 2 but applies to the car only
    assert e.cars.disabled and e.cars.value == 2 and e.result.attrs["cars"] == 1
    assert len(e.passage_figure.axes) == 2 and e.sweep_settings()["cars"] == 1 and e.errors == []


def test_a_wheel_flat_on_the_leading_wheel(tmp_path):
    e = Explorer(profile="smooth", speed=300.0, flat_length=50.0, flat_kind="new", cache_dir=tmp_path, jobs=1)
    e.update()
    ds = e.result
    # ballast: sleeper spacing 0.6 m, so the flat meets the rail at 0.3 m (and every 2 pi 0.46 m)
    assert ds.attrs["wheel_defects"] == "new flat of 0.05 m on wheel 0 at 0.3 m"
    assert "0.3 m" in e.flat_info.value and "2.89 m" in e.flat_info.value
    flat = rb.wheel_flat(length=0.05, kind="new", wheel=0, position=0.3)
    ref = rb.daf(rb.simulate(speed=300.0, profile="smooth", wheel_defects=[flat]))
    for k in ("daf_contact", "daf_pad", "contact_loss_time"):
        assert float(e.daf[k]) == pytest.approx(float(ref[k]), rel=EXACT)
    # depth of a new flat: the chord's sagitta R - sqrt(R^2 - L^2/4) = 0.46 - sqrt(0.2116 -
    # 0.000625) = 0.679 mm; sampled at the steps (2.5 mm apart at 300 km/h, dt 30 us), the
    # deepest sample lies within 1.25 mm of the centre: depth - xi^2/2R, 0.25 % less at most
    r = ds.irregularity_at_wheel.values[0]
    assert r.max() == pytest.approx(0.46 - math.sqrt(0.46**2 - 0.025**2), rel=5e-3)
    circ = 2 * math.pi * 0.46
    xi = (ds.x_wheel.values[0, r.argmax()] - 0.3 + circ / 2) % circ - circ / 2
    assert abs(xi) <= 1.3e-3
    assert "new flat 50 mm on wheel 0 (leading)" in e.passage_plot.title.get_text()  # wheels from 0
    assert e.flats(rb.load_track("rheda2000"))[0].position == pytest.approx(0.325)  # half of 0.65 m
    e.flat_length.value = 0.0
    assert "wheel_defects" not in e.result.attrs and e.flat_info.value == "" and e.errors == []


def test_quality_class_scales_the_d1_profile(tmp_path):
    e = Explorer(speed=300.0, quality="C", cache_dir=tmp_path, jobs=1)
    e.update()
    # data/standards/en13848_6.toml, 230-300 km/h: class C up to 1.0 mm
    assert e.result_std == pytest.approx(1.0e-3) and "class C: std 1.00 mm" in e.quality_info.value
    # the scaled realisation runs the named D1's run-in, on a rail long enough for it
    from railbook.explorer.cases import profile_length

    r_in = rb.make_case(speed=300.0, profile="D1").run_in
    long_d1 = rb.irregularity("D1", 1, std=1.0e-3, length=profile_length("quarter_bogie", 1, "hs17t", r_in))
    ref = rb.daf(rb.simulate(speed=300.0, profile=long_d1, run_in=r_in))
    assert float(e.daf.daf_contact) == pytest.approx(float(ref.daf_contact), rel=EXACT)
    assert e.quality_std.disabled and "scaled to std 1.00 mm (C)" in e.passage_plot.title.get_text()
    # the unscaled profile's own std: the scale is 1, the same passage as the named D1 (the
    # same samples through the same spline; 1e-9 for the rounding of std / rms)
    e.quality_std.value = rb.band_rms("D1") * 1e3
    e.quality.value = "std"
    assert not e.quality_std.disabled
    plain = rb.daf(rb.simulate(speed=300.0, profile="D1"))
    assert float(e.daf.daf_contact) == pytest.approx(float(plain.daf_contact), rel=1e-9)
    e.profile.value = "D2"  # the classes are for D1 only
    assert e.quality.disabled and e.result_std is None and e.result.attrs["profile"] == "D2"
    assert e.errors == []


def test_quality_std_text_and_the_speed_bands():
    # the paper's D1 PSD, 1.18 mm: class C at 200 km/h (C <= 1.2 mm), class D at 300 (D <= 1.5)
    assert quality_std("paper", 200.0) == (None, "paper PSD: std 1.18 mm, class C (160-230 km/h)")
    assert "class D (230-300 km/h)" in quality_std("paper", 300.0)[1]
    std, text = quality_std("B", 360.0)  # above the table: its highest band's limits, said so
    assert std == quality.class_std("B", 300.0) == pytest.approx(0.7e-3)
    assert "the class table stops at 300 km/h" in text
    std, text = quality_std("std", 250.0, 2.0)
    assert std == pytest.approx(2.0e-3) and "class E" in text  # worse than D's 1.5 mm
    with pytest.raises(ValueError, match=r"quality_std = 0.0 is not allowed"):
        quality_std("std", 250.0, 0.0)


def test_quality_class_sweep_runs_the_same_cases(tmp_path):
    e = Explorer(
        sweep_tracks=("ballast",),
        sweep_speeds=(220.0, 240.0, 20.0),
        realisations=1,
        quality="C",
        cache_dir=tmp_path,
        jobs=1,
    )
    sw = e.sweep()
    # the class C limit of each speed band: 1.2 mm (160-230 km/h), 1.0 mm (230-300 km/h)
    assert sw.irregularity_std.values == pytest.approx([1.2e-3, 1.0e-3])
    from railbook.explorer.cases import profile_length

    for v, std in ((220.0, 1.2e-3), (240.0, 1.0e-3)):
        r_in = rb.make_case(speed=v, profile="D1").run_in  # the named D1's run-in
        r = rb.irregularity("D1", 1, std=std, length=profile_length("quarter_bogie", 1, "hs17t", r_in))
        ref = rb.daf(rb.simulate(speed=v, profile=r, run_in=r_in))
        got = sw.sel(track="ballast", profile="D1", speed=v, realization=1)
        for k in ("daf_contact", "daf_pad", "daf_primary"):
            assert float(got[k]) == pytest.approx(float(ref[k]), rel=EXACT)
    assert "2/2 cases (0 from the cache)" in e.progress_text.value
    assert len(list(tmp_path.glob("*.json"))) == 2 and e.paper_values() == {}
    assert "scaled to class C" in e.sweep_figure.texts[0].get_text()
    again = e.sweep()
    assert "2/2 cases (2 from the cache)" in e.progress_text.value
    assert np.array_equal(again.daf_contact.values, sw.daf_contact.values) and e.errors == []


def test_wheel_flat_sweep_runs_the_same_cases(tmp_path):
    e = Explorer(
        sweep_tracks=("rheda2000",),
        sweep_speeds=(300.0, 300.0, 20.0),
        realisations=1,
        flat_length=30.0,
        cache_dir=tmp_path,
        jobs=1,
    )
    sw = e.sweep()
    flat = rb.wheel_flat(length=0.03, kind="rounded", wheel=0, position=0.325)  # Rheda: 0.65 m / 2
    ref = rb.daf(rb.simulate(track="rheda2000", speed=300.0, profile="D1", wheel_defects=[flat]))
    got = sw.sel(track="rheda2000", profile="D1", speed=300.0, realization=1)
    assert float(got.daf_contact) == pytest.approx(float(ref.daf_contact), rel=EXACT)
    assert "rounded flat of 30 mm on wheel 0 meeting the rail at 0.325 m" in sw.attrs["wheel_defects"]
    assert e.paper_values() == {} and "_flat" in e.sweep_view.file_name() and e.errors == []


def test_own_sweep_can_be_stopped(tmp_path):
    e = Explorer(
        sweep_tracks=("ballast",),
        sweep_speeds=(200.0, 360.0, 20.0),
        realisations=3,
        quality="B",
        cache_dir=tmp_path,
        jobs=1,
    )
    th = e.start_sweep()
    e.stop_sweep()
    th.join(120)
    assert not e.sweeping and "stopped" in e.sweep_status.value and e.sweep_result is None
    assert len(list(tmp_path.glob("*.json"))) < 27 and e.errors == []


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"track": "nope"}, r"track = 'nope' is not allowed; it must be one of"),
        ({"cars": 5}, r"cars = 5 is not allowed; it must be an integer in \[1, 4\]"),
        ({"flat_length": -1.0}, r"flat_length = -1.0 is not allowed; it must be a number in \[0, 100\] mm"),
        ({"flat_kind": "square"}, r"flat_kind = 'square' is not allowed; it must be one of new, rounded"),
        ({"quality": "F"}, r"quality = 'F' is not allowed; it must be one of paper, A, B, C, D, std"),
        ({"quality_std": 0.0}, r"quality_std = 0.0 is not allowed; it must be a number in \[0.05, 10\] mm"),
        ({"model": "tram"}, r"model = 'tram' is not allowed"),
        ({"speed": 1000.0}, r"speed = 1000.0 is not allowed; it must be a number in \[100, 400\] km/h"),
        ({"speed": True}, r"speed = True is not allowed"),
        ({"profile": "D3"}, r"profile = 'D3' is not allowed"),
        ({"seed": -1}, r"seed = -1 is not allowed; it must be an integer in \[0, 10000\]"),
        ({"contact": "rigid"}, r"contact = 'rigid' is not allowed"),
        ({"pad_stiffness": 0.0}, r"pad_stiffness = 0.0 is not allowed"),
        ({"sweep_tracks": ["ballast", "x"]}, r"sweep_tracks = 'x' is not allowed"),
        ({"sweep_speeds": (300.0, 200.0)}, r"sweep_speeds = \(300.0, 200.0\) is not allowed"),
        ({"realisations": 0}, r"realisations = 0 is not allowed; it must be an integer in \[1, 50\]"),
        ({"jobs": 0}, r"jobs = 0 is not allowed; it must be an integer >= 1"),
        ({"cache_dir": 3}, r"cache_dir = 3 is not allowed"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Explorer(**kwargs)


def test_numpy_scalars_are_accepted(tmp_path):
    e = Explorer(speed=np.float64(300.0), seed=np.int64(2), realisations=np.int64(1), cache_dir=tmp_path)
    assert e.speed.value == 300.0 and e.seed.value == 2 and e.realisations.value == 1


def test_a_line_file_runs_in_the_explorer(ex, tmp_path):
    """A [[segments]] file is a track like any other: the passage runs along the line (its
    wheel flat and pad slider too); the slider stands at the first segment's pad."""
    path = tmp_path / "approach.toml"
    path.write_text(
        'name = "approach"\n'
        '[[segments]]\ntrack = "ballast"\nlength = { value = 60.0, unit = "m", source = "test" }\n'
        '[[segments]]\ntrack = "rheda2000"\nlength = { value = 60.0, unit = "m", source = "test" }\n'
    )
    ex.profile.value = "smooth"
    ex.track_file.value = str(path)
    assert ex.errors == [] and ex.result.attrs["track"] == "approach"
    assert ex.pad.value == pytest.approx(100.0)
    assert ex.result.sizes["sleeper"] == rb.load_track(path).n_supports
    assert "k_p = 100 / 40 kN/mm" in ex.passage_plot.title.get_text()  # the segments' pads
    ex.pad.value = 70.0  # moved: every segment's pad
    assert ex.result.attrs["track.segments.1.track.pad_stiffness"] == pytest.approx(70e6)
    assert "k_p = 70 kN/mm" in ex.passage_plot.title.get_text() and ex.errors == []
    ex.track_file.value = ""
    ex.profile.value = "D1"


# --- a parameter field swept (issue 24): the explorer's sweep is rb.sweep(parameters=...) ---------
def test_a_parameter_sweep_equals_rb_sweep_and_comes_from_the_cache(tmp_path):
    e = Explorer(
        profile="D2",
        sweep_tracks=("ballast",),
        sweep_speeds=(250.0, 300.0, 50.0),
        realisations=1,
        sweep_pad="slider",
        pad_stiffness=200.0,
        cache_dir=tmp_path,
        jobs=1,
    )
    e.sweep_field.value = "pad_stiffness"
    e.sweep_values.value = "40 kN/mm, 100e6"  # with a unit, and a number in SI [N/m]
    # a swept pad stiffness: the slider (200 kN/mm) and the sweep's k_p choice are not used
    assert e.sweep_pad.disabled and "the pad slider is not used" in e.parameter_info.value
    sw = e.sweep()
    params = {"pad_stiffness": ["40 kN/mm", 100e6]}
    one = dict(tracks=("ballast",), profiles=("D2",), speeds=(250.0, 300.0), seeds=(1,), parameters=params)
    ref = rb.sweep(**one, jobs=1)
    assert (
        sw.daf_contact.dims
        == ref.daf_contact.dims
        == (
            "track",
            "profile",
            "speed",
            "realization",
            "pad_stiffness",
        )
    )
    assert list(sw.pad_stiffness.values) == [40e6, 100e6] and sw.pad_stiffness.attrs["units"] == "N/m"
    for k in ("daf_contact", "daf_pad", "daf_primary"):
        np.testing.assert_allclose(sw[k].values, ref[k].values, rtol=EXACT, atol=0.0)
    assert "4/4 cases (0 from the cache)" in e.progress_text.value
    assert "the pad slider is not used" in e.sweep_status.value and "largest" in e.sweep_status.value
    assert "track[ballast].pad_stiffness" not in sw.attrs and sw.attrs["parameter"] == "pad_stiffness"
    assert e.paper_values() == {} and "k_p swept (pad_stiffness)" in e.sweep_figure.texts[0].get_text()
    # DAF against the values in the unit typed first, one curve per speed (one realisation:
    # the curve itself), the speeds in the legend
    assert [ax.get_xlabel() for ax in e.sweep_figure.axes] == ["pad_stiffness [kN/mm]"] * 3
    legend = [t.get_text() for t in e.sweep_figure.legends[0].get_texts()]
    assert "250 km/h" in legend and "300 km/h" in legend
    for j, v in enumerate((250.0, 300.0)):
        x, y = shown(e.sweep_figure.axes[1].lines[j])
        assert x.tolist() == [40.0, 100.0]
        assert np.array_equal(y, sw.daf_pad.sel(speed=v).squeeze().values)
    # the exported netCDF carries the parameter dimension
    e.prepare_sweep_netcdf()
    path = tmp_path / "study.nc"
    path.write_bytes(data_uri(e.sweep_nc_link.value, "application/x-netcdf"))
    back = rb.open_dataset(path)
    assert back.daf_contact.dims == sw.daf_contact.dims and "_pad_stiffness" in e.sweep_view.file_name()
    assert np.array_equal(back.pad_stiffness.values, [40e6, 100e6])
    assert np.array_equal(back.daf_contact.values, sw.daf_contact.values)
    # the same cases: rb.sweep finds all of them in the explorer's cache, and so does a rerun
    seen = []
    rb.sweep(**one, jobs=1, cache=tmp_path, progress=lambda done, total, cached: seen.append(cached))
    assert seen[-1] == 4
    again = e.sweep()
    assert "4/4 cases (4 from the cache)" in e.progress_text.value
    assert np.array_equal(again.daf_contact.values, sw.daf_contact.values)
    assert len(list(tmp_path.glob("*.json"))) == 4 and e.errors == [] and e.error.value == ""


def test_a_bad_parameter_is_reported_before_anything_is_computed(tmp_path, monkeypatch):
    import html

    from railbook import engine

    monkeypatch.setattr(engine, "run_group", lambda cases: pytest.fail("computed"))
    e = Explorer(
        profile="smooth",
        sweep_tracks=("ballast",),
        sweep_speeds=(300.0, 300.0, 20.0),
        realisations=1,
        cache_dir=tmp_path,
        jobs=1,
    )
    assert "no parameter swept" in e.parameter_info.value and not e.sweep_pad.disabled
    for field, values, message in [
        ("pad_stifness", "40 kN/mm", "'pad_stifness' is not a numeric field of a track"),
        ("pad_stiffness", "40 kN/mm, 60 kg", "the unit 'kg' (read as 'kilogram') is of dimension [mass]"),
        ("pad_stiffness", "60 kN/m", "60000 N/m is outside 1e+07 to 2e+09 N/m"),  # implausible
        ("pad_stiffness", "sixty", "'sixty' is not allowed; it must be a number with an optional unit"),
        ("pad_stiffness", " , ", "pad_stiffness = [] is not allowed; give at least one value"),
        ("slab.thickness", "0.3 m", "'slab.thickness' is not allowed for track 'ballast': it has no slab"),
        ("flat.length", "30 mm", "'flat.length' is not allowed without wheel_defects"),
    ]:
        e.sweep_field.value, e.sweep_values.value = field, values
        e.sweep_button.click()  # the page's way: reported in the status line, not raised
        assert not e.sweeping and message in html.unescape(e.sweep_status.value), (field, values)
        assert message in html.unescape(e.parameter_info.value), (field, values)  # said while typing
    e.flat_length.value = 30.0  # with a flat, the flat's length is a field: said at once
    assert "flat.length: wheel flat length [m]: 30 mm" in html.unescape(e.parameter_info.value)
    e.flat_length.value = 0.0
    with pytest.raises(ValueError, match="is not allowed without wheel_defects"):
        e.sweep()  # the notebook's way raises
    assert e.sweep_result is None and list(tmp_path.glob("*.json")) == []
    assert e.errors == [] and e.error.value == ""
    with pytest.raises(ValueError, match="'pad_stifness' is not a numeric field"):
        Explorer(sweep_field="pad_stifness", sweep_values="40 kN/mm")
    with pytest.raises(ValueError, match=r"sweep_values = 40 is not allowed; it must be a string"):
        Explorer(sweep_field="pad_stiffness", sweep_values=40)


def test_a_parameter_sweep_of_one_speed_is_drawn_against_the_value(tmp_path):
    e = Explorer(
        profile="smooth",
        sweep_tracks=("ballast",),
        sweep_speeds=(300.0, 300.0, 20.0),
        realisations=1,
        sweep_field="rail.second_moment",
        sweep_values="3500 cm^4, 2500 cm^4",
        cache_dir=tmp_path,
        jobs=1,
    )
    sw = e.sweep()
    assert list(sw["rail.second_moment"].values) == pytest.approx([3.5e-5, 2.5e-5], rel=1e-14)
    ax = e.sweep_figure.axes[0]
    assert ax.get_xlabel() == "rail.second_moment [cm^4]"
    x, y = shown(ax.lines[1])  # after the realisation: the mean, in the order of the values
    assert x.tolist() == [2500.0, 3500.0]
    assert np.array_equal(y, sw.daf_contact.squeeze().values[::-1])
    assert "at a train speed of 300 km/h" in e.sweep_figure.legends[0].get_title().get_text()
    assert not e.sweep_pad.disabled and e.errors == []
