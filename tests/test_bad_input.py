"""Bad and awkward input, one table per public function and CLI subcommand (issue 13).

Every row is an input a demanding user could give; the call must end in a ValueError (a
ParameterError for parameter files) whose message names the argument and says what is
allowed, before any long computation: never a TypeError, KeyError, OSError, OverflowError
or MemoryError from deep inside, never a silently wrong result. A second table holds
awkward inputs that are right and must be accepted (numpy scalars, odd but valid files).
Property-based tests (hypothesis) cover the CLI's speed parser and read_profile.

Rows marked xfail(strict=True) are defects other owners are fixing; each reason says who.
"""

import math
import signal
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import railbook as rb
from railbook.cli import MAX_SPEEDS, main, parse_speeds
from railbook.track import MAX_FREQUENCIES


def lead(why):
    return pytest.mark.xfail(strict=True, reason=f"lead: {why}")


def loader(why):
    return pytest.mark.xfail(strict=True, reason=f"parameter loader: {why}")


@pytest.fixture(scope="module")
def passage():
    """A short passage on a smooth rail (daf's input)."""
    return rb.simulate(profile="smooth", speed=300.0)


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    """A folder with a file, a folder and nothing else."""
    d = tmp_path_factory.mktemp("places")
    (d / "afile").write_text("x")
    (d / "adir").mkdir()
    return d


def _flat():
    r = rb.irregularity("D1", seed=1) * 0.0
    r.attrs = {}
    return r


def _ids(rows):
    """A readable id per table row: its first field (a pytest.param's too)."""
    return [repr(getattr(r, "values", r)[0])[:70] for r in rows]


def _call(fn, kwargs, message):
    with pytest.raises(ValueError, match=message):
        fn(**kwargs)


# --- simulate ---------------------------------------------------------------------------
NOT_ALLOWED = "is not allowed"
SIMULATE = [
    ({"track": 5}, r"track = 5 is not allowed"),
    ({"track": None}, r"track = None is not allowed"),
    ({"track": ""}, r"track = '' is neither a bundled track .* nor a path to a TOML file"),
    ({"model": "full"}, r"model = 'full' is not allowed; it must be one of"),
    ({"model": 5}, r"model = 5 is not allowed; it must be one of"),
    ({"model": ["half_axle"]}, r"model = \['half_axle'\] is not allowed"),
    ({"speed": "300"}, r"speed = '300' km/h is not allowed; it must be a number in \[10, 500\]"),
    ({"speed": None}, r"speed = None km/h is not allowed"),
    ({"speed": True}, r"speed = True km/h is not allowed"),
    ({"speed": math.nan}, r"speed = nan km/h is not allowed"),
    ({"speed": math.inf}, r"speed = inf km/h is not allowed"),
    ({"speed": -3.0}, r"speed = -3.0 km/h is not allowed"),
    ({"speed": 1e4}, r"speed = 10000.0 km/h is not allowed"),
    ({"speed": np.float64(5.0)}, r"speed = .*5\.0.* km/h is not allowed; it must be a number in \[10, 500\]"),
    ({"profile": "D4"}, r"profile = 'D4' is not allowed; it must be one of D1, D2, smooth"),
    ({"profile": 5}, r"profile = int is not allowed; it must be one of"),
    ({"profile": None}, r"profile = NoneType is not allowed; it must be one of"),
    ({"seed": -1}, r"seed = -1 is not allowed; it must be an integer in \[0, 2147483647\]"),
    ({"seed": 1.5}, r"seed = 1.5 is not allowed; it must be an integer"),
    ({"seed": True}, r"seed = True is not allowed; it must be an integer"),
    ({"seed": "1"}, r"seed = '1' is not allowed; it must be an integer"),
    ({"seed": 2**31}, r"seed = 2147483648 is not allowed; it must be an integer in \[0, 2147483647\]"),
    ({"seed": 2**63}, r"seed = 9223372036854775808 is not allowed"),
    ({"contact": "rigid"}, r"contact = 'rigid' is not allowed; it must be one of linear, hertz"),
    ({"contact": None}, r"contact = None is not allowed"),
    ({"vehicle": 5}, r"vehicle = 5 is not allowed"),
    ({"dt": 0.0}, r"dt = 0.0 s is not allowed; it must be > 0"),
    ({"dt": -1e-5}, r"dt = -1e-05 s is not allowed"),
    ({"dt": math.nan}, r"dt = nan s is not allowed"),
    ({"dt": "1e-5"}, r"dt = '1e-5' s is not allowed"),
    ({"dt": True}, r"dt = True s is not allowed"),
    ({"dt": 1e-3}, r"dt = 0.001 s is not allowed; it must be > 0 and at most"),
    ({"elements_per_bay": 3}, r"elements_per_bay = 3 is not allowed; it must be an even integer >= 2"),
    ({"elements_per_bay": 0}, r"elements_per_bay = 0 is not allowed"),
    ({"elements_per_bay": 2.0}, r"elements_per_bay = 2.0 is not allowed"),
    ({"elements_per_bay": True}, r"elements_per_bay = True is not allowed"),
    ({"psd": "sncf"}, r"psd = 'sncf' is not allowed; it must be one of"),
    ({"psd": None}, r"psd = None is not allowed"),
    ({"x_start": "a"}, r"x_start = 'a' is not allowed; it must be a finite number \[m\]"),
    ({"x_start": math.nan}, r"x_start = nan is not allowed; it must be a finite number \[m\]"),
    ({"x_end": -40.0}, r"x_end = -40.0 is not allowed; it must be larger than x_start"),
    ({"x_end": 1e7}, r"x_end = 10000000.0 m: the wheels would run over .*; they must stay within"),
    ({"element_correction": "no"}, r"element_correction = 'no' is not allowed; it must be True or False"),
    ({"element_correction": 0}, r"element_correction = 0 is not allowed; it must be True or False"),
    ({"steps_per_period": 1}, r"steps_per_period = 1 is not allowed; it must be an integer >= 2"),
    ({"steps_per_period": 2.5}, r"steps_per_period = 2.5 is not allowed"),
    (
        {"window": np.array([20.0, 30.0])},
        r"^window = array\(\[20., 30.\]\) is not allowed; .*\[5, 500\] \[m\]$",
    ),
    ({"window": np.array(["auto"])}, r"^window = array\(\['auto'\]"),
    ({"run_in": np.array([0.0, 10.0])}, r"^run_in = array\(\[ 0., 10.\]\) is not allowed"),
]


@pytest.mark.parametrize("kwargs, message", SIMULATE, ids=[repr(k) for k, _ in SIMULATE])
def test_simulate(kwargs, message):
    _call(rb.simulate, kwargs, message)


def _profile(values, x=None, **attrs):
    x = np.arange(-60.0, 60.001, 0.25) if x is None else x
    return xr.DataArray(np.broadcast_to(values, x.shape).copy(), dims="x", coords={"x": x}, attrs=attrs)


PROFILES = [
    ("millimetres read as metres", _profile(1.2), r"most likely millimetres|are the values millimetres"),
    ("NaN", _profile(np.where(np.arange(481) == 7, np.nan, 0.0)), r"must not hold NaN"),
    ("too short", _profile(0.0, x=np.arange(-10.0, 10.0, 0.25)), r"the run needs at least"),
    ("too coarse", _profile(0.0, x=np.arange(-60.0, 61.0, 1.0)), r"spacing 1 m is too coarse"),
    (
        "not increasing",
        _profile(0.0, x=np.r_[np.arange(-60.0, 0.0, 0.25), np.arange(60.0, 0.0, -0.25)]),
        r"strictly increasing",
    ),
    ("2-D", xr.DataArray(np.zeros((2, 3)), dims=("x", "y")), r"profile = DataArray is not allowed"),
]


@pytest.mark.parametrize("what, profile, message", PROFILES, ids=[p[0] for p in PROFILES])
def test_simulate_profiles(what, profile, message):
    _call(rb.simulate, {"profile": profile, "speed": 200.0}, message)


def test_simulate_accepts_numpy_scalars():
    ds = rb.simulate(
        speed=np.float32(120.0),
        seed=np.int64(2),
        profile="smooth",
        elements_per_bay=np.int64(2),
        dt=np.float64(5e-5),
    )
    assert ds.attrs["speed"] == 120.0 and ds.attrs["seed"] == 2 and ds.attrs["elements_per_bay"] == 2


def test_simulate_records_element_correction():
    ds = rb.simulate(profile="smooth", speed=200.0, element_correction=np.bool_(False))
    assert ds.attrs["element_correction"] == 0


# --- sweep --------------------------------------------------------------------------------
ONE = dict(tracks=("ballast",), profiles=("smooth",), speeds=(200.0,), seeds=(1,), jobs=1)
SWEEP = [
    ({"tracks": ()}, r"tracks = \[\] is not allowed"),
    ({"tracks": 5}, r"track = 5 is not allowed"),
    ({"tracks": ("ballast", "ballast")}, r"track names must be distinct"),
    ({"profiles": ("D4",)}, r"profiles: profile = 'D4' is not allowed; it must be one of D1, D2, smooth"),
    ({"profiles": (5,)}, r"profiles: profile = int is not allowed"),
    ({"speeds": ()}, r"speeds = \[\] is not allowed"),
    ({"speeds": ("a",)}, r"speed = 'a' km/h is not allowed"),
    ({"speeds": (200.0, 200.0)}, r"speeds = \[200.0, 200.0\] must be distinct"),
    ({"speeds": (200.0, math.nan)}, r"speed = nan km/h is not allowed"),
    ({"seeds": (1, -2)}, r"seed = -2 is not allowed"),
    ({"seeds": (2**31,)}, r"seed = 2147483648 is not allowed"),
    ({"seeds": (1.5,)}, r"seed = 1.5 is not allowed"),
    ({"jobs": 0}, r"jobs = 0 is not allowed; it must be an integer in \[1, \d+\]"),
    ({"jobs": True}, r"jobs = True is not allowed"),
    ({"jobs": 2.0}, r"jobs = 2.0 is not allowed"),
    ({"jobs": 10**6}, r"jobs = 1000000 is not allowed; it must be an integer in \[1, \d+\]"),
    ({"executor": "pool"}, r"executor = 'pool' is not allowed; it must be a concurrent.futures.Executor"),
    ({"progress": "no"}, r"progress = 'no' is not allowed; it must be True, False, None or a callable"),
    ({"progress": 1}, r"progress = 1 is not allowed"),
    ({"cache": 5}, r"cache = 5 is not allowed; it must be a file or folder name"),
    ({"cache": ""}, r"cache = '' is not allowed; it must be a non-empty"),
    ({"model": "full"}, r"model = 'full' is not allowed"),
    ({"contact": "rigid"}, r"contact = 'rigid' is not allowed"),
    ({"dt": 1e-3}, r"dt = 0.001 s is not allowed"),
    ({"psd": "sncf"}, r"psd = 'sncf' is not allowed"),
    ({"elements_per_bay": 3}, r"elements_per_bay = 3 is not allowed"),
]


@pytest.mark.parametrize("kwargs, message", SWEEP, ids=[repr(k) for k, _ in SWEEP])
def test_sweep(kwargs, message):
    _call(rb.sweep, {**ONE, **kwargs}, message)


@pytest.mark.parametrize(
    "where, message",
    [
        ("afile", r"cache = '.*afile' is not allowed; it is a file, not a folder"),
        ("afile/sub", r"cache = '.*afile/sub' is not allowed; '.*afile' is a file"),
    ],
)
def test_sweep_cache_places(places, where, message):
    _call(rb.sweep, {**ONE, "cache": str(places / where)}, message)


# --- daf ------------------------------------------------------------------------------------
DAF = [
    ("int", lambda p: {"ds": 5}, r"ds = int is not allowed; it must be the Dataset of one passage"),
    ("None", lambda p: {"ds": None}, r"ds = NoneType is not allowed"),
    ("a DataArray", lambda p: {"ds": p["contact_force"]}, r"ds = DataArray is not allowed"),
    ("its DAFs", lambda p: {"ds": rb.daf(p)}, r"ds = Dataset is not allowed"),
    (
        "window -1",
        lambda p: {"ds": p, "window": -1},
        r"window = -1 m is not allowed; it must be a number > 0",
    ),
    ("window 0", lambda p: {"ds": p, "window": 0.0}, r"window = 0.0 m is not allowed"),
    ("window nan", lambda p: {"ds": p, "window": math.nan}, r"window = nan m is not allowed"),
    ("window str", lambda p: {"ds": p, "window": "30"}, r"window = '30' m is not allowed"),
    ("window True", lambda p: {"ds": p, "window": True}, r"window = True m is not allowed"),
]


@pytest.mark.parametrize("what, make, message", DAF, ids=[d[0] for d in DAF])
def test_daf(passage, what, make, message):
    _call(rb.daf, make(passage), message)


def test_daf_of_a_sweep_is_refused():
    sw = rb.sweep(**ONE)
    _call(rb.daf, {"ds": sw}, r"ds = Dataset is not allowed; .*a sweep already holds its DAFs")


def test_daf_accepts_numpy_window(passage):
    assert float(rb.daf(passage, window=np.float32(30.0)).daf_contact) == float(rb.daf(passage).daf_contact)


# --- irregularity -----------------------------------------------------------------------------
IRREGULARITY = [
    ({"band": "D3"}, r"band = 'D3' is not allowed; it must be one of D1, D2"),
    ({"band": "d1"}, r"band = 'd1' is not allowed"),
    ({"band": None}, r"band = None is not allowed"),
    ({"band": (3, 1)}, r"band = \(3, 1\) is not allowed; wavelengths must satisfy"),
    ({"band": (0, 3)}, r"band = \(0, 3\) is not allowed"),
    ({"band": (1, math.inf)}, r"band = \(1, inf\) is not allowed"),
    ({"band": (1, 2, 3)}, r"band = \(1, 2, 3\) is not allowed"),
    ({"band": ("a", 3)}, r"band = \('a', 3\) is not allowed"),
    ({"seed": 1.5}, r"seed = 1.5 is not allowed"),
    ({"seed": -1}, r"seed = -1 is not allowed"),
    ({"seed": 2**31}, r"seed = 2147483648 is not allowed"),
    ({"length": -3}, r"length = -3 is not allowed; it must be a number in \(0, 2048\]"),
    ({"length": 0}, r"length = 0 is not allowed"),
    ({"length": 1e7}, r"length = 10000000.0 is not allowed"),
    ({"length": "a"}, r"length = 'a' is not allowed"),
    ({"length": math.nan}, r"length = nan is not allowed"),
    ({"psd": "sncf"}, r"psd = 'sncf' is not allowed"),
    ({"dx": 1.0}, r"dx = 1.0 is not allowed; it must be > 0 and at most shortest wavelength / 8"),
    ({"dx": 0.0}, r"dx = 0.0 is not allowed"),
    ({"dx": -1.0}, r"dx = -1.0 is not allowed"),
    ({"dx": "a"}, r"dx = 'a' is not allowed"),
    ({"dx": math.nan}, r"dx = nan is not allowed"),
    ({"std": 0.0}, r"std = 0.0 is not allowed"),
    ({"std": 1.0}, r"std = 1.0 is not allowed"),
    ({"std": "a"}, r"std = 'a' is not allowed"),
]


@pytest.mark.parametrize("kwargs, message", IRREGULARITY, ids=_ids(IRREGULARITY))
def test_irregularity(kwargs, message):
    _call(rb.irregularity, kwargs, message)


# inputs that ask for too much memory run in a process limited to 4 GiB of address space, so
# that a missing bound fails fast with MemoryError instead of swapping the machine
BOUNDED = [
    ("rb.irregularity(band=(1e-6, 3))", r"GB of memory; the limit is .*RAILBOOK_MAX_MEMORY_GB"),
    ("rb.irregularity(dx=1e-6)", r"GB of memory; the limit is .*RAILBOOK_MAX_MEMORY_GB"),
    ("rb.simulate(dt=1e-12)", r"time steps; the limit is .*RAILBOOK_MAX_STEPS"),
    ("rb.simulate(elements_per_bay=100_000)", r"GB of memory; the limit is .*RAILBOOK_MAX_MEMORY_GB"),
    ("rb.receptance('ballast', [1.0], elements_per_bay=100_000)", r"GB of memory; the limit is"),
    ("rb.track_modes('ballast', n=10**10)", r"n = 10000000000 is not allowed"),
    ("rb.cosine_defect(rb.irregularity(), length=1e-9)", r"the limit is \d+: use a shorter profile"),
]


@pytest.mark.parametrize("call, message", BOUNDED, ids=_ids(BOUNDED))
def test_resource_bounds(call, message):
    import resource

    code = f"""
import railbook as rb
try:
    {call}
    print("no error")
except Exception as exc:
    print(type(exc).__name__ + ": " + str(exc))
"""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))

    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, preexec_fn=limit
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("ValueError: "), r.stdout
    assert __import__("re").search(message, r.stdout), r.stdout


def test_irregularity_accepts_numpy_scalars():
    a = rb.irregularity("D1", seed=np.int64(3), length=np.float64(100.0), dx=np.float32(0.25))
    b = rb.irregularity("D1", seed=3, length=100.0, dx=0.25)
    xr.testing.assert_identical(a, b)


# --- read_profile -------------------------------------------------------------------------
X = np.round(np.arange(-60.0, 60.001, 0.25), 2)
R = np.round(1e-3 * np.sin(2 * np.pi * X / 7.0), 9)
XR = list(zip(X.tolist(), R.tolist()))
ROWS = "".join(f"{a!r},{b!r}\n" for a, b in XR)
LINES = ROWS.splitlines(True)
PEAK_LINE = 2 + int(np.argmax(np.abs(R)))  # file line of the largest |r|, below one header line


def _csv(tmp_path, text, name="p.csv", encoding="utf-8", raw=None):
    p = tmp_path / name
    p.write_bytes(raw if raw is not None else text.encode(encoding))
    return p


READ_PROFILE_FILES = [
    # (what, file text or bytes, kwargs, message)
    ("empty", "", {}, r"no line holds numbers in columns 0 \(x \[m\]\) and 1"),
    ("only a header", "x,r\n", {}, r"no line holds numbers"),
    ("three rows", "x,r\n0,1e-3\n1,1e-3\n2,1e-3\n", {}, r"3 row\(s\) of numbers; at least 4 are needed"),
    (
        "a word in the data",
        "x,r\n" + "".join(LINES[:2]) + "1.0,abc\n" + "".join(LINES[2:]),
        {},
        r"p.csv, line 4: 'abc' in column 1 is not a number",
    ),
    (
        "a short row",
        "x,r\n" + ROWS.splitlines(True)[0] + "7.5\n" + ROWS,
        {},
        r"p.csv, line 3: 1 column\(s\) with delimiter ','",
    ),
    ("NaN on line 3", "x,r\n0,1e-3\n1,nan\n2,1e-3\n3,1e-3\n", {}, r"p.csv, line 3: data row 2 holds NaN"),
    ("inf", "x,r\n0,1e-3\n1,1e-3\n2,inf\n3,1e-3\n", {}, r"line 4: data row 3 holds NaN or an infinite"),
    (
        "repeated x",
        "x,r\n0,1e-3\n1,1e-3\n1,1e-3\n3,1e-3\n",
        {},
        r"positions must increase strictly; x = 1.0 m follows x = 1.0 m \(lines 3 and 4\)",
    ),
    ("reversed", "x,r\n3,1e-3\n2,1e-3\n1,1e-3\n0,1e-3\n", {}, r"reverse the rows"),
    (
        "millimetres read as metres",
        "x,r_mm\n" + "".join(f"{a!r},{1e3 * b!r}\n" for a, b in XR),
        {},
        rf"p.csv, line {PEAK_LINE}: an irregularity of -1 m is not plausible; "
        r".*look like millimetres: pass units='mm'",
    ),
    (
        "micrometres read as millimetres",
        "x,r_um\n" + "".join(f"{a!r},{1e6 * b!r}\n" for a, b in XR),
        {"units": "mm"},
        rf"line {PEAK_LINE}: an irregularity of -1000 mm is not plausible; "
        r".*check r_column = 1 and units = 'mm'",
    ),
    (
        "decimal commas",
        "x;r\n" + ROWS.replace(",", ";").replace(".", ","),
        {},
        r"look like they use a decimal comma: pass decimal=','",
    ),
    ("Latin-1 header", None, {}, r"p.csv, line 1: byte 0xf3 is not UTF-8 .*Latin-1"),
    ("UTF-16 without BOM", None, {}, r"p.csv: it holds NUL bytes.*UTF-16 without a byte order mark"),
    ("binary", None, {}, r"p.csv: it holds NUL bytes"),
    ("bad UTF-16 after its BOM", None, {}, r"starts with a UTF-16-LE byte order mark but is not valid"),
    (
        "too coarse for D2",
        "x,r\n" + ROWS,
        {"band": "D2"},
        r"spacing up to 0.25 m is too coarse for band 'D2'",
    ),
]
_RAW = {
    "Latin-1 header": ("Posición;Nivelación\n" + ROWS.replace(",", ";")).encode("latin-1"),
    "UTF-16 without BOM": ("x,r\n" + ROWS).encode("utf-16-le"),
    "binary": b"CDF\x02\x00\x00\x00\x00\x00\x01",
    "bad UTF-16 after its BOM": b"\xff\xfe" + "x,r\n".encode("utf-16-le") + b"\x00\xd8",
}


@pytest.mark.parametrize(
    "what, text, kwargs, message", READ_PROFILE_FILES, ids=[r[0] for r in READ_PROFILE_FILES]
)
def test_read_profile_files(tmp_path, what, text, kwargs, message):
    p = _csv(tmp_path, text, raw=_RAW.get(what))
    _call(rb.read_profile, {"path": p, **kwargs}, message)


READ_PROFILE_ARGS = [
    ({"path": 5}, r"path = 5 is not allowed; it must be a file or folder name"),
    ({"path": None}, r"path = None is not allowed"),
    ({"path": ""}, r"path = '' is not allowed"),
    ({"path": "no/such.csv"}, r"path = 'no/such.csv' is not allowed; no such file"),
    ({"units": "cm"}, r"units = 'cm' is not allowed; it must be 'm' or 'mm'"),
    ({"units": ["m"]}, r"units = \['m'\] is not allowed"),
    ({"units": None}, r"units = None is not allowed"),
    ({"x_column": -1}, r"x_column = -1 is not allowed; it must be an integer >= 0"),
    ({"r_column": 1.0}, r"r_column = 1.0 is not allowed"),
    ({"r_column": True}, r"r_column = True is not allowed"),
    ({"r_column": 0}, r"r_column = 0 is not allowed; it must differ from x_column = 0"),
    ({"r_column": 5}, r"line 2: 2 column\(s\)|no line holds numbers in columns 0 \(x \[m\]\) and 5"),
    ({"delimiter": "ab"}, r"delimiter = 'ab' is not allowed"),
    ({"delimiter": "."}, r"delimiter = '.' is not allowed"),
    ({"delimiter": 5}, r"delimiter = 5 is not allowed"),
    ({"delimiter": ",", "decimal": ","}, r"delimiter = ',' is not allowed; .*nor the decimal separator"),
    ({"delimiter": ";"}, r"no line holds numbers in columns 0 \(x \[m\]\) and 1 .* with delimiter ';'"),
    ({"decimal": ";"}, r"decimal = ';' is not allowed; it must be '.' or ','"),
    ({"band": "D3"}, r"band = 'D3' is not allowed"),
]


@pytest.mark.parametrize("kwargs, message", READ_PROFILE_ARGS, ids=[repr(k) for k, _ in READ_PROFILE_ARGS])
def test_read_profile_arguments(tmp_path, kwargs, message):
    p = _csv(tmp_path, "x,r\n" + ROWS)
    _call(rb.read_profile, {"path": p, **kwargs}, message)


def test_read_profile_folder(places):
    _call(rb.read_profile, {"path": places / "adir"}, r"is not allowed; it is a folder, not a CSV file")


AWKWARD_CSV = [
    # (what, text, kwargs): each must read exactly (X, R)
    ("UTF-8 BOM", "\ufeffx,r\n" + ROWS, {}),
    ("two header lines", "Line 040, track 1\nx [m],r [m]\n" + ROWS, {}),
    ("no header", ROWS, {}),
    ("semicolons", "x;r\n" + ROWS.replace(",", ";"), {}),
    ("tabs, CRLF", "x\tr\r\n" + ROWS.replace(",", "\t").replace("\n", "\r\n"), {}),
    ("old Mac CR", "x,r\r" + ROWS.replace("\n", "\r"), {}),
    ("blanks", " x   r\n" + ROWS.replace(",", "   "), {}),
    ("comma and blank", "x, r\n" + ROWS.replace(",", ", "), {}),
    ("quoted", '"x","r"\n' + "".join(f'"{a!r}","{b!r}"\n' for a, b in XR), {}),
    ("comments, blank lines", "# exported\n\nx,r\n" + ROWS[:100] + "\n# mid\n\n" + ROWS[100:] + "\n\n", {}),
    ("decimal commas", "x;r\n" + ROWS.replace(",", ";").replace(".", ","), {"decimal": ","}),
    (
        "millimetres",
        "x,r\n" + "".join(f"{a!r},{1e3 * b!r}\n" for a, b in XR),
        {"units": "mm"},
    ),
    (
        "extra columns",
        "km,x,z,r\n" + "".join(f"1,{a!r},9,{b!r}\n" for a, b in XR),
        {"x_column": 1, "r_column": 3},
    ),
    ("UTF-16 with BOM", None, {}),
]


@pytest.mark.parametrize("what, text, kwargs", AWKWARD_CSV, ids=[a[0] for a in AWKWARD_CSV])
def test_read_profile_awkward_but_valid(tmp_path, what, text, kwargs):
    if what == "comments, blank lines":  # ROWS[:100] ends mid-line: split at a line end instead
        lines = ROWS.splitlines(True)
        text = "# exported\n\nx,r\n" + "".join(lines[:5]) + "\n# mid\n\n" + "".join(lines[5:]) + "\n\n"
    raw = ("x,r\n" + ROWS).encode("utf-16") if what == "UTF-16 with BOM" else None
    p = _csv(tmp_path, text, raw=raw)
    prof = rb.read_profile(p, **kwargs)
    np.testing.assert_array_equal(prof["x"].values, X)
    scale = 1e-3 if kwargs.get("units") == "mm" else 1.0
    # millimetres: r = (1e3 R) * 1e-3 differs from R by a rounding of each product
    np.testing.assert_allclose(prof.values, R, rtol=0, atol=1e-18 if scale == 1.0 else 1e-15)


# --- defects ---------------------------------------------------------------------------------
DEFECTS = [
    (rb.cosine_defect, {"r": None}, r"r = NoneType is not allowed; it must be a profile"),
    (rb.cosine_defect, {"r": 5}, r"r = int is not allowed"),
    (rb.cosine_defect, {"position": math.nan}, r"position = nan is not allowed"),
    (
        rb.cosine_defect,
        {"position": 1e6},
        r"position = 1000000.0 is not allowed: the defect .* must lie within",
    ),
    (rb.cosine_defect, {"position": "0"}, r"position = '0' is not allowed"),
    (rb.cosine_defect, {"depth": 0.1}, r"depth = 0.1 is not allowed"),
    (rb.cosine_defect, {"depth": 0.0}, r"depth = 0.0 is not allowed"),
    (rb.cosine_defect, {"depth": "1e-3"}, r"depth = '1e-3' is not allowed"),
    (rb.cosine_defect, {"depth": math.nan}, r"depth = nan is not allowed"),
    (rb.cosine_defect, {"length": 0.0}, r"length = 0.0 is not allowed"),
    (rb.cosine_defect, {"length": 30.0}, r"length = 30.0 is not allowed"),
    (rb.cosine_defect, {"length": True}, r"length = True is not allowed"),
    (rb.dipped_joint, {"r": None}, r"r = NoneType is not allowed"),
    (rb.dipped_joint, {"position": math.inf}, r"position = inf is not allowed"),
    (rb.dipped_joint, {"position": -1e6}, r"position = -1000000.0 is not allowed"),
    (rb.dipped_joint, {"dip_angle": 0.5}, r"dip_angle = 0.5 is not allowed"),
    (rb.dipped_joint, {"dip_angle": -0.01}, r"dip_angle = -0.01 is not allowed"),
    (rb.dipped_joint, {"extent": 0.0}, r"extent = 0.0 is not allowed"),
    (rb.dipped_joint, {"extent": "0.6"}, r"extent = '0.6' is not allowed"),
]


@pytest.mark.parametrize("fn, kwargs, message", DEFECTS, ids=[f"{f.__name__}-{k!r}" for f, k, _ in DEFECTS])
def test_defects(fn, kwargs, message):
    _call(fn, {"r": _flat(), **kwargs}, message)


# --- receptance, track_modes, vehicle_eigenfrequencies ----------------------------------------
RECEPTANCE = [
    ({"frequency": None}, r"frequency = None is not allowed; it must be a number or a 1-D sequence"),
    ({"frequency": "100"}, r"frequency = '100' is not allowed"),
    ({"frequency": ["100"]}, r"frequency = \['100'\] is not allowed"),
    ({"frequency": [True, False]}, r"frequency = \[True, False\] is not allowed"),
    ({"frequency": [[1.0, 2.0]]}, r"frequency = \[\[1.0, 2.0\]\] is not allowed"),
    ({"frequency": [1.0, [2.0]]}, r"frequency = \[1.0, \[2.0\]\] is not allowed"),
    ({"frequency": []}, r"frequency = \[\] is not allowed; it must hold at least one frequency"),
    ({"frequency": [-1.0]}, r"frequency = \[-1.0\] is not allowed; it must be finite and >= 0"),
    ({"frequency": [100.0, math.nan]}, r"must be finite and >= 0 \[Hz\] \(value 1 is nan\)"),
    ({"frequency": [math.inf]}, r"frequency = \[inf\] is not allowed"),
    ({"frequency": [1j]}, r"frequency = \[1j\] is not allowed"),
    (
        {"frequency": np.zeros(MAX_FREQUENCIES + 1)},
        r"array of 1000001 values is not allowed; .*several calls",
    ),
    (
        {"frequency": np.ones(900_000)},
        r"900000 frequencies on track 'ballast' \(\d+ DOF .*split the frequencies",
    ),
    ({"position": "centre"}, r"position = 'centre' is not allowed; it must be 'midspan' or 'sleeper'"),
    ({"position": 0.3}, r"position = 0.3 is not allowed"),
    ({"position": None}, r"position = None is not allowed"),
    ({"elements_per_bay": 3}, r"elements_per_bay = 3 is not allowed; it must be an even integer >= 2"),
    ({"elements_per_bay": True}, r"elements_per_bay = True is not allowed"),
    ({"elements_per_bay": 8.0}, r"elements_per_bay = 8.0 is not allowed"),
    ({"track": 5}, r"track = 5 is not allowed"),
]


@pytest.mark.parametrize("kwargs, message", RECEPTANCE, ids=[repr(k)[:60] for k, _ in RECEPTANCE])
def test_receptance(kwargs, message):
    _call(rb.receptance, {"track": "ballast", "frequency": [100.0], **kwargs}, message)


def test_receptance_of_an_assembled_model_keeps_its_mesh():
    tm = rb.assemble("ballast", 2)
    _call(
        rb.receptance,
        {"track": tm, "frequency": [100.0], "elements_per_bay": 8},
        r"elements_per_bay = 8 is not allowed with an assembled TrackModel of 2 elements per bay",
    )
    a = rb.receptance(tm, [100.0], elements_per_bay=2).values  # its own value is fine
    assert a == pytest.approx(rb.receptance("ballast", [100.0], elements_per_bay=2).values, rel=1e-12)


TRACK_MODES = [
    ({"fmin": 0}, r"fmin = 0 is not allowed; it must be a finite number > 0 \[Hz\]"),
    ({"fmin": -20.0}, r"fmin = -20.0 is not allowed"),
    ({"fmin": "20"}, r"fmin = '20' is not allowed"),
    ({"fmin": math.nan}, r"fmin = nan is not allowed"),
    (
        {"fmin": 2000.0, "fmax": 20.0},
        r"fmax = 20.0 is not allowed; it must be a finite number > fmin = 2000.0",
    ),
    ({"fmax": math.inf}, r"fmax = inf is not allowed"),
    ({"fmax": 20.0}, r"fmax = 20.0 is not allowed"),
    ({"n": 2}, r"n = 2 is not allowed; it must be an integer in \[3, 1000000\]"),
    ({"n": 4000.0}, r"n = 4000.0 is not allowed"),
    ({"n": True}, r"n = True is not allowed"),
    ({"n": 10**10}, r"n = 10000000000 is not allowed"),
    ({"prominence": 0}, r"prominence = 0 is not allowed; it must be a finite number > 0 \[decades\]"),
    ({"prominence": -1}, r"prominence = -1 is not allowed"),
    ({"prominence": math.nan}, r"prominence = nan is not allowed"),
    ({"position": "centre"}, r"position = 'centre' is not allowed"),
    ({"elements_per_bay": 5}, r"elements_per_bay = 5 is not allowed"),
    ({"n": 999_999, "elements_per_bay": 8}, r"999999 frequencies on track 'ballast' .*DOF solves"),
]


@pytest.mark.parametrize("kwargs, message", TRACK_MODES, ids=[repr(k) for k, _ in TRACK_MODES])
def test_track_modes(kwargs, message):
    _call(rb.track_modes, {"track": "ballast", **kwargs}, message)


def test_track_modes_accepts_numpy_scalars():
    a = rb.track_modes("ballast", fmin=np.float32(900.0), fmax=np.int64(1300), n=np.int64(400))
    b = rb.track_modes("ballast", fmin=900.0, fmax=1300.0, n=400)
    np.testing.assert_array_equal(a, b)
    assert len(a) == 1 and 1000 < a[0] < 1100  # the pinned-pinned peak, near 1067 Hz


EIGEN = [
    ({"model": "full"}, r"model = 'full' is not allowed; it must be one of"),
    ({"model": 5}, r"model = 5 is not allowed"),
    ({"model": None}, r"model = None is not allowed"),
    ({"vehicle": 5}, r"vehicle = 5 is not allowed"),
    ({"vehicle": "nope"}, r"vehicle = 'nope' is neither a bundled vehicle"),
]


@pytest.mark.parametrize("kwargs, message", EIGEN, ids=[repr(k) for k, _ in EIGEN])
def test_vehicle_eigenfrequencies(kwargs, message):
    _call(rb.vehicle_eigenfrequencies, {"model": "quarter_bogie", **kwargs}, message)


# --- to_netcdf, open_dataset ------------------------------------------------------------------
def _small():
    return xr.Dataset({"a": ("t", np.arange(3.0))}, coords={"t": np.arange(3)}, attrs={"title": "x"})


NETCDF_WRITE = [
    (
        "ds int",
        lambda d: {"ds": 5, "path": d / "x.nc"},
        r"ds = int is not allowed; it must be an xarray.Dataset",
    ),
    (
        "ds DataArray",
        lambda d: {"ds": _small()["a"], "path": d / "x.nc"},
        r"ds = DataArray is not allowed; .*to_dataset",
    ),
    (
        "path int",
        lambda d: {"ds": _small(), "path": 5},
        r"path = 5 is not allowed; it must be a file or folder name",
    ),
    ("path empty", lambda d: {"ds": _small(), "path": ""}, r"path = '' is not allowed"),
    (
        "path a folder",
        lambda d: {"ds": _small(), "path": d / "adir"},
        r"path = '.*adir' is not allowed; it is a folder",
    ),
    (
        "path under a file",
        lambda d: {"ds": _small(), "path": d / "afile" / "x.nc"},
        r"path = '.*x.nc' is not allowed; '.*afile' is a file",
    ),
    (
        "a dict attribute",
        lambda d: {"ds": _small().assign_attrs(meta={"a": 1}), "path": d / "x.nc"},
        r"ds cannot be written to .* as netCDF 3",
    ),
    (
        "a 64-bit integer",
        lambda d: {"ds": _small().assign(big=((), np.int64(2**40))), "path": d / "x.nc"},
        r"ds cannot be written to .* as netCDF 3: .*integers must fit 32 bits",
    ),
]


@pytest.mark.parametrize("what, make, message", NETCDF_WRITE, ids=[n[0] for n in NETCDF_WRITE])
def test_to_netcdf(places, what, make, message):
    _call(rb.to_netcdf, make(places), message)
    assert not (places / "x.nc").exists()


NETCDF_OPEN = [
    ("int", lambda d: 5, r"path = 5 is not allowed"),
    ("missing", lambda d: d / "missing.nc", r"path = '.*missing.nc' is not allowed; no such file"),
    ("a folder", lambda d: d / "adir", r"path = '.*adir' is not allowed; it is a folder, not a netCDF file"),
    ("a text file", lambda d: d / "afile", r"afile: not a netCDF file \(it starts with b'x'"),
]


@pytest.mark.parametrize("what, make, message", NETCDF_OPEN, ids=[n[0] for n in NETCDF_OPEN])
def test_open_dataset(places, what, make, message):
    _call(rb.open_dataset, {"path": make(places)}, message)


# --- the command line ----------------------------------------------------------------------
CLI = [
    # (argv, message on stderr); every one exits with status 2
    (["simulate", "--speed", "-3"], r"railbook simulate: error: speed = -3.0 km/h is not allowed"),
    (["simulate", "--speed", "inf"], r"speed = inf km/h is not allowed"),
    (["simulate", "--speed", "nan"], r"speed = nan km/h is not allowed"),
    (["simulate", "--speed", "fast"], r"argument --speed: invalid float value: 'fast'"),
    (["simulate", "--seed", "-1"], r"seed = -1 is not allowed"),
    (["simulate", "--seed", "1.5"], r"argument --seed: invalid int value: '1.5'"),
    (["simulate", "--seed", str(2**63)], r"seed = 9223372036854775808 is not allowed"),
    (["simulate", "--dt", "0"], r"dt = 0.0 s is not allowed"),
    (["simulate", "--dt", "nan"], r"dt = nan s is not allowed"),
    (["simulate", "--profile", "D4"], r"profile = 'D4' is not allowed"),
    (["simulate", "--track", "nope"], r"track = 'nope' is neither a bundled track"),
    (["simulate", "--model", "full"], r"argument --model: invalid choice: 'full'"),
    (["simulate", "--contact", "nope"], r"argument --contact: invalid choice: 'nope'"),
    (["simulate", "--quiet", "yes"], r"unrecognized arguments: yes"),
    (["simulate", "--out", ""], r"--out = '' is not allowed; it must be a non-empty file or folder name"),
    (
        ["simulate", "--out", "{adir}"],
        r"--out = '.*adir' is not allowed; it is a folder: give a file name in it",
    ),
    (["simulate", "--out", "{afile}/run.nc"], r"--out = '.*run.nc' is not allowed; '.*afile' is a file"),
    (
        ["sweep", "--speeds", "300:200:10"],
        r"--speeds '300:200:10' is not allowed; the stop must be >= the start",
    ),
    (
        ["sweep", "--speeds", "200:inf:20"],
        r"--speeds '200:inf:20' is not allowed; stop must be a finite number",
    ),
    (["sweep", "--speeds", "200:300:0"], r"the step must be > 0"),
    (["sweep", "--speeds", "200:300:-10"], r"the step must be > 0"),
    (["sweep", "--speeds", "10:500:1e-7"], r"it asks for 4.9e\+09 speeds and at most 10000 are allowed"),
    (["sweep", "--speeds", "fast"], r"--speeds 'fast' is not allowed; the value 'fast' is not a number"),
    (["sweep", "--speeds", "200:300"], r"use start:stop:step"),
    (["sweep", "--speeds", "200", "200"], r"--speeds: 200 km/h is given twice"),
    (["sweep", "--speeds", "900"], r"speed = 900.0 km/h is not allowed"),
    (["sweep", "--seeds", "-1"], r"seed = -1 is not allowed"),
    (["sweep", "--seeds", "x"], r"argument --seeds: invalid int value: 'x'"),
    (["sweep", "--jobs", "0"], r"jobs = 0 is not allowed; it must be an integer in \[1, \d+\]"),
    (["sweep", "--jobs", "100000"], r"jobs = 100000 is not allowed"),
    (["sweep", "--profiles", "D4"], r"profiles: profile = 'D4' is not allowed"),
    (["sweep", "--tracks", "nope"], r"track = 'nope' is neither a bundled track"),
    (["sweep", "--cache", ""], r"--cache = '' is not allowed"),
    (["sweep", "--cache", "{afile}"], r"--cache = '.*afile' is not allowed; it is a file, not a folder"),
    (["sweep", "--cache", "{afile}/c"], r"--cache = '.*c' is not allowed; '.*afile' is a file"),
    (["sweep", "--out", "{adir}"], r"--out = '.*adir' is not allowed; it is a folder"),
    (["modes", "--vehicle", "nope"], r"vehicle = 'nope' is neither a bundled vehicle"),
    (["reproduce", "nope"], r"unknown notebook\(s\) nope; available:"),
    (
        ["reproduce", "-p", "output_dir", "x"],
        r"-p output_dir is not allowed; reproduce sets it itself \(--out\)",
    ),
    (["reproduce", "-p", "cache_dir", "x"], r"-p cache_dir is not allowed"),
    (
        ["reproduce", "-p", "no such", "1"],
        r"-p 'no such' is not allowed; a notebook parameter is a Python name",
    ),
    (["reproduce", "-p", "speeds_of_light", "1"], r"unknown parameter\(s\) speeds_of_light"),
    (["reproduce", "--out", "{afile}"], r"--out = '.*afile' is not allowed; it is a file, not a folder"),
    (["reproduce", "--cache", "{afile}"], r"--cache = '.*afile' is not allowed; it is a file, not a folder"),
]


@pytest.mark.parametrize("argv, message", CLI, ids=[" ".join(a) for a, _ in CLI])
def test_cli(places, capsys, argv, message):
    argv = [a.format(afile=places / "afile", adir=places / "adir") for a in argv]
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own errors: usage and one error line
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2, err
    assert "Traceback" not in err
    assert len([line for line in err.splitlines() if "error" in line]) == 1, err
    assert __import__("re").search(message, err), err


def test_cli_error_is_one_line_without_traceback(places):
    r = subprocess.run(
        [sys.executable, "-m", "railbook.cli", "sweep", "--cache", str(places / "afile"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("railbook sweep: error: --cache = "), r.stderr


def test_cli_accepts_awkward_speeds():
    assert parse_speeds(["200:201:0.1"]) == [
        200.0 + i / 10 for i in range(11)
    ]  # decimal steps, stop included
    assert parse_speeds([" 250 ", "1e2", "300:320:10"]) == [250.0, 100.0, 300.0, 310.0, 320.0]
    assert parse_speeds(["200:205:10"]) == [200.0]  # stop not on the grid: not included
    assert len(parse_speeds([f"10:{10 + MAX_SPEEDS - 1}:1"])) == MAX_SPEEDS


# --- property-based tests -------------------------------------------------------------------
PROPERTY = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
_decimal = st.decimals(min_value=-1000, max_value=1000, places=3, allow_nan=False, allow_infinity=False)


@PROPERTY
@given(
    start=_decimal, span=st.integers(0, 2000), step=st.decimals(min_value="0.001", max_value=100, places=3)
)
def test_parse_speeds_ranges_are_exact(start, span, step):
    stop = start + span * step / 7  # any stop, on the grid or not
    got = parse_speeds([f"{start}:{stop}:{step}"])
    n = int((stop - start) // step) + 1  # exact decimal arithmetic
    assert got == [float(start + i * step) for i in range(n)]
    assert got[0] == float(start) and got[-1] <= float(stop)


@PROPERTY
@given(st.lists(st.text(alphabet="0123456789.:-+eEinfa_ x", max_size=12), min_size=1, max_size=4))
def test_parse_speeds_never_fails_from_inside(values):
    try:
        got = parse_speeds(values)
    except ValueError as exc:
        assert "--speeds" in str(exc)
        return
    assert len(got) <= MAX_SPEEDS and len(set(got)) == len(got)
    assert all(isinstance(v, float) and math.isfinite(v) for v in got)


@PROPERTY
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_parse_speeds_reads_every_float_back(v):
    assert parse_speeds([repr(v)]) == [v]


_DIALECTS = {
    "comma": (",", "{}", "."),
    "semicolon": (";", "{}", "."),
    "tab": ("\t", "{}", "."),
    "blanks": ("   ", "{}", "."),
    "quoted": (",", '"{}"', "."),
    "decimal comma": (";", "{}", ","),
}


@PROPERTY
@given(
    data=st.data(),
    dialect=st.sampled_from(sorted(_DIALECTS)),
    header=st.lists(st.text(alphabet="abcxyz [](),;:m_-/", min_size=1, max_size=20), max_size=3),
    bom=st.booleans(),
    newline=st.sampled_from(["\n", "\r\n", "\r"]),
    units=st.sampled_from(["m", "mm"]),
)
def test_read_profile_round_trip(tmp_path, data, dialect, header, bom, newline, units):
    n = data.draw(st.integers(4, 40))
    steps = data.draw(st.lists(st.floats(1e-3, 0.25), min_size=n - 1, max_size=n - 1))
    x = np.cumsum([data.draw(st.floats(-100.0, 100.0))] + steps)
    limit = 0.05 if units == "m" else 50.0
    r = np.array(data.draw(st.lists(st.floats(-limit, limit), min_size=n, max_size=n)))
    sep, quote, dec = _DIALECTS[dialect]

    def cell(v):
        return quote.format(repr(float(v)).replace(".", dec))

    head = [h for h in header if h.strip()]  # no digits in them: never a row of numbers
    lines = head + [f"{cell(a)}{sep}{cell(b)}" for a, b in zip(x, r)]
    text = newline.join(lines) + newline
    p = tmp_path / "prof.csv"
    p.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode())
    prof = rb.read_profile(p, units=units, decimal=dec)
    np.testing.assert_array_equal(prof["x"].values, x)
    np.testing.assert_array_equal(prof.values, r * (1e-3 if units == "mm" else 1.0))
    assert prof.attrs["header_lines"] == len(head)


# --- a signal's exit status (SIGTERM is handled like Ctrl-C) ----------------------------------
def test_sigterm_is_handled_in_the_main_thread_only():
    """main() installs its SIGTERM handler for the call and restores the previous one."""
    before = signal.getsignal(signal.SIGTERM)
    assert main(["sweep", "--speeds", "fast"]) == 2
    assert signal.getsignal(signal.SIGTERM) is before
