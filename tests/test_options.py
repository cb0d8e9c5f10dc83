"""One passage signature: simulate, make_case, sweep and the command line take every option of
railbook.options.OPTIONS with the same name, check and default."""

import inspect
import subprocess
import sys

import numpy as np
import pytest

import railbook as rb
from railbook import cli, options


def test_simulate_and_make_case_take_every_option_with_its_default():
    for f in (rb.simulate, rb.make_case):
        params = inspect.signature(f).parameters
        assert list(params) == [o.name for o in options.OPTIONS]
        for o in options.OPTIONS:
            assert params[o.name].default == o.default
        for o in options.OPTIONS:  # documented, with the same words
            assert f"{o.name} : {o.type}" in f.__doc__


def test_sweep_takes_every_other_option():
    params = inspect.signature(rb.sweep).parameters
    for o in options.OPTIONS:
        name = options.PLURAL.get(o.name, o.name)
        assert name in params, name
        if o.name not in options.PLURAL and o.name != "model":
            assert params[name].default == o.default
            assert params[name].kind is inspect.Parameter.KEYWORD_ONLY


def test_every_option_has_a_command_line_flag():
    """The CLI's flags come from the options: a new option without a way to read it fails here."""
    assert set(cli.CLI_TYPES) == {o.name for o in options.OPTIONS}
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for command, plural in (("simulate", False), ("sweep", True)):
        flags = {s for a in sub.choices[command]._actions for s in a.option_strings}
        for o in options.OPTIONS:
            flag = "--" + options.PLURAL[o.name] if plural and o.name in options.PLURAL else o.flag
            assert flag in flags, (command, flag)


def test_a_train_with_a_flat_sweeps_with_its_per_wheel_dafs():
    flat = rb.wheel_flat(0.04, position=0.3)
    sw = rb.sweep(
        tracks=("ballast",),
        profiles=("smooth",),
        speeds=(200.0,),
        seeds=(1,),
        wheel_defects=[flat],
        model="car",
        cars=2,
        jobs=1,
    )
    per_wheel = sw["daf_contact_per_wheel"].squeeze()
    assert per_wheel.sizes["wheel"] == 8 and int(sw.cars) == 2
    one = rb.daf(
        rb.simulate(track="ballast", profile="smooth", speed=200.0, model="car", cars=2, wheel_defects=[flat])
    )
    np.testing.assert_allclose(per_wheel.values, one["daf_contact_per_wheel"].values, rtol=1e-12)
    assert per_wheel.values[0] > per_wheel.values[1:].max()  # the flat is on the leading wheel
    assert sw["max_pad_force_along_track"].squeeze().notnull().sum() > 100


def test_an_option_given_a_list_adds_a_dimension():
    sw = rb.sweep(
        tracks=("ballast",),
        profiles=("smooth",),
        speeds=(200.0,),
        seeds=(1,),
        contact=["linear", "hertz"],
        jobs=1,
    )
    assert sw["daf_contact"].dims[-1] == "contact" and list(sw.contact.values) == ["linear", "hertz"]
    hertz = rb.daf(rb.simulate(track="ballast", profile="smooth", speed=200.0, contact="hertz"))
    assert float(sw.daf_contact.sel(contact="hertz").squeeze()) == pytest.approx(
        float(hertz.daf_contact), rel=1e-12
    )


def _railbook(*argv):
    return subprocess.run(
        [sys.executable, "-m", "railbook", *argv], capture_output=True, text=True, timeout=600
    )


def test_command_line_train_with_a_flat(tmp_path):
    r = _railbook(
        "simulate",
        "--model",
        "car",
        "--cars",
        "2",
        "--wheel-flat",
        "0.04:new",
        "--speed",
        "200",
        "--profile",
        "smooth",
    )
    assert r.returncode == 0, r.stderr
    assert "daf_contact" in r.stdout
    out = tmp_path / "sw.nc"
    r = _railbook(
        "sweep", "--tracks", "ballast", "--profiles", "smooth", "--speeds", "200", "--seeds", "1",
        "--wheel-flat", "0.04", "--model", "car", "--jobs", "1", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    sw = rb.open_dataset(out)
    assert sw["daf_contact_per_wheel"].sizes["wheel"] == 4 and "wheel_defects" not in sw.dims


def test_version():
    r = _railbook("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"railbook {rb.__version__}"


def test_bad_option_names_the_option():
    with pytest.raises(TypeError, match="simulate"):
        rb.simulate(speedd=300.0)
    with pytest.raises(ValueError, match=r"cars = 0 is not allowed; it must be an integer from 1 to 64"):
        rb.simulate(model="car", cars=0)
    with pytest.raises(
        ValueError, match=r"element_correction = 'yes' is not allowed; it must be True or False"
    ):
        rb.make_case(element_correction="yes")


def test_the_command_line_reads_window_none_and_auto_in_any_case():
    parser = cli.build_parser()
    for words, window in (
        (["--window", "none"], None),
        (["--window", "AUTO"], "auto"),
        (["--window", "30"], 30.0),
    ):
        args = parser.parse_args(["simulate", *words])
        assert cli.passage_options(args)["window"] == window
    args = parser.parse_args(["sweep", "--window", "none", "20"])
    assert cli.passage_options(args, sweep=True)["window"] == [None, 20.0]
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--window", "wide"])


def test_a_signal_inside_the_compiled_loop_comes_out_as_the_interrupt():
    # numba reports a KeyboardInterrupt raised while its loop calls back into Python as a
    # SystemError ("returned a result with an exception set"): railbook.integration.signal_in
    # finds the interrupt in the chain (the command line's SIGTERM is one too)
    from railbook.integration import signal_in

    stop = cli.Terminated()
    try:
        try:
            raise stop
        except KeyboardInterrupt:
            raise SystemError("returned a result with an exception set") from None
    except SystemError as error:
        wrapped = error
    wrapped.__context__ = SystemError("an outer one")
    wrapped.__context__.__context__ = stop
    assert signal_in(wrapped) is stop
    plain = SystemError("a bug")
    assert signal_in(plain) is plain
