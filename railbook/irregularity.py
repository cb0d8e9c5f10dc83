"""Random vertical track irregularities: PSDs, band-limited synthesis, checks, imports.

Conventions
-----------
Every PSD here is one-sided in the angular wavenumber Omega [rad/m]. Each has a
*normalisation* ``norm``: the variance of the profile is ``integral Phi(Omega) dOmega / norm``.

- Claus & Schiehlen (the paper's eq. 6): ``norm = 2 pi`` (docs/model.md: A_n = sqrt(Phi dOmega / 2 pi)),
  Phi in [m^2 / (rad/m)] scaled by 2 pi, i.e. a PSD per unit cyclic wavenumber [m^3].
- German high-speed spectra and FRA classes: ``norm = 1``, S in [m^2 / (rad/m)].

Synthesis (eq. 10 as docs/model.md reads it): r(x) = sqrt(2) sum A_n cos(Omega_n x + phi_n),
A_n = sqrt(Phi(Omega_n) dOmega / norm), Omega_n at the mid-points of N equal intervals of
the band, phi_n uniform on [0, 2 pi) from ``numpy.random.default_rng(seed)``. dOmega is
fixed by the band alone (period 2 pi / dOmega = PERIOD), so a realisation depends only on
(psd, band, seed) and is the same function of x whatever the length or sampling asked for.
It is evaluated with one FFT. Positions x are centred on the model centre; r > 0 is a dip.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .base import checks
from .base.defaults import MAX_PROFILE_AMPLITUDE, SAMPLES_PER_WAVELENGTH

#: least spatial period of a realisation [m]: 2 pi / dOmega >= PERIOD, at least twice any
#: profile length
PERIOD = 4096.0
#: bands of the paper (wavelengths [m]); the paper's "D2" is *not* EN 13848-5's D2 (25-70 m)
BANDS = {"D1": (3.0, 25.0), "D2": (0.05, 3.0)}
#: default profile length [m]: covers every bundled model (up to 97.5 m) with margin
DEFAULT_LENGTH = 120.0


@dataclass(frozen=True)
class PSD:
    """A one-sided vertical-profile PSD.

    Attributes
    ----------
    name : str
    func : callable
        Omega [rad/m] -> Phi [units]
    norm : float
        variance = integral Phi dOmega / norm
    units : str
    source : str
    """

    name: str
    func: Callable
    norm: float
    units: str
    source: str

    def __call__(self, omega):
        return self.func(np.asarray(omega, dtype=float))


def _cs_form(A, omega_r, omega_c):
    return lambda w: A * omega_c**2 / ((omega_r**2 + w**2) * (omega_c**2 + w**2))


def _fra_form(A_cm2, omega_c, k=0.25):
    # FRA: S_v = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)) in cm^2/(rad/m)
    return lambda w: 1e-4 * k * A_cm2 * omega_c**2 / (w**2 * (w**2 + omega_c**2))


_FRA_A = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}  # cm^2 rad/m
_GERMAN = (
    "German high-speed spectrum (ORE B176 / DB), as tabulated e.g. by Zhai (2020), "
    "Vehicle-Track Coupled Dynamics, Table 2.6"
)
_FRA = (
    "FRA track classes (Hamid & Yang 1981; Garg & Dukkipati 1984, Dynamics of Railway Vehicle "
    "Systems, Table 3.2); k = 0.25"
)

PSDS = {
    "claus_schiehlen": PSD(
        "claus_schiehlen",
        _cs_form(3.65e-6, 0.0206, 0.8246),
        2 * np.pi,
        "m^3 (per cycle/m)",
        "Claus & Schiehlen (1998) via the paper, eqs. (6)-(9): A = 3.65e-6 rad m, "
        "Omega_r = 0.0206 rad/m, Omega_c = 0.8246 rad/m",
    ),
    "german_low": PSD(
        "german_low",
        _cs_form(4.032e-7, 0.0206, 0.8246),
        1.0,
        "m^2/(rad/m)",
        _GERMAN + ": low interference, A_v = 4.032e-7 m rad",
    ),
    "german_high": PSD(
        "german_high",
        _cs_form(1.080e-6, 0.0206, 0.8246),
        1.0,
        "m^2/(rad/m)",
        _GERMAN + ": high interference, A_v = 1.080e-6 m rad",
    ),
}
for _c, _a in _FRA_A.items():
    PSDS[f"fra{_c}"] = PSD(
        f"fra{_c}",
        _fra_form(_a, 0.8245),
        1.0,
        "m^2/(rad/m)",
        _FRA + f": class {_c}, A_v = {_a} cm^2 rad/m, Omega_c = 0.8245 rad/m",
    )


def get_psd(psd) -> PSD:
    """A PSD by name (see ``PSDS``) or the PSD itself."""
    if isinstance(psd, PSD):
        return psd
    if psd not in PSDS:
        raise ValueError(f"psd = {psd!r} is not allowed; it must be one of {', '.join(PSDS)}")
    return PSDS[psd]


def band_limits(band) -> tuple[float, float]:
    """(shortest, longest) wavelength [m] of a band name or a (min, max) tuple."""
    if isinstance(band, str):
        if band not in BANDS:
            raise ValueError(
                f"band = {band!r} is not allowed; it must be one of "
                f"{', '.join(BANDS)} or a (shortest, longest) wavelength tuple [m]"
            )
        return BANDS[band]
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(
            f"band = {band!r} is not allowed; it must be one of {', '.join(BANDS)} "
            "or a (shortest, longest) wavelength tuple [m]"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi <= PERIOD / 2):
        raise ValueError(
            f"band = {band!r} is not allowed; wavelengths must satisfy "
            f"0 < shortest < longest <= {PERIOD / 2:g} m"
        )
    return lo, hi


def _harmonics(band):
    lmin, lmax = band_limits(band)
    wmin, wmax = 2 * np.pi / lmax, 2 * np.pi / lmin
    dw0 = 2 * np.pi / PERIOD
    N = max(1, int(math.ceil((wmax - wmin) / dw0)))
    dw = (wmax - wmin) / N
    return wmin, dw, N


def band_rms(band, psd="claus_schiehlen", n=20001) -> float:
    """RMS of the profile in a band from the analytic PSD: sqrt(int Phi dOmega / norm) [m].

    Parameters
    ----------
    band : {"D1", "D2"} or (float, float)
        the paper's D1 (wavelengths 3-25 m), D2 (0.05-3 m) or (shortest, longest) [m]
    psd : str or PSD
        the spectrum (see ``PSDS``)
    n : int
        points of the log-spaced wavenumber grid of the integral

    Returns
    -------
    float
        [m] the band's RMS

    Examples
    --------
    >>> import railbook as rb
    >>> round(rb.band_rms("D1") * 1e3, 2), round(rb.band_rms("D2") * 1e3, 3)  # [mm]
    (1.18, 0.115)
    """
    p = get_psd(psd)
    lmin, lmax = band_limits(band)
    w = np.geomspace(2 * np.pi / lmax, 2 * np.pi / lmin, n)
    return float(np.sqrt(np.trapezoid(p(w), w) / p.norm))


def grid_spacing(band, dx: float) -> float:
    """The sample spacing used for a requested maximum spacing dx [m].

    The realisation of a band is periodic with period P = 2 pi / dOmega (>= PERIOD); the
    spacing is the largest P / 2^k not above dx, so samples lie on its FFT grid.
    """
    _, dw, _ = _harmonics(band)
    P = 2 * np.pi / dw
    return P / 2 ** math.ceil(math.log2(P / dx) - 1e-12)


def default_spacing(band) -> float:
    """[m] the sample spacing of a profile whose ``dx`` is not given (:func:`irregularity`):
    :func:`grid_spacing` of the shortest wavelength / SAMPLES_PER_WAVELENGTH."""
    return grid_spacing(band, band_limits(band)[0] / SAMPLES_PER_WAVELENGTH)


def half_samples(length: float, h: float) -> int:
    """n: a profile of ``length`` [m] sampled every ``h`` [m] (:func:`grid_spacing`) has the
    samples x = k h, k = -n..n (:func:`irregularity`)."""
    return int(math.ceil(0.5 * length / h - 1e-9))


def _evaluate(band, seed, psd, k, h, driver=""):
    """r(x) of the realisation (band, seed, psd) at x = k h, h = PERIOD / 2^m, by one FFT;
    ``driver`` names the argument that sets h in a size refusal."""
    from .base import limits

    p = get_psd(psd)
    wmin, dw, N = _harmonics(band)
    M = int(round(2 * np.pi / (dw * h)))
    # harmonics (phase, frequency, amplitude) and three complex FFT buffers of length M
    limits.check_memory(
        24.0 * N + 48.0 * M,
        f"{driver or f'dx = {h:g} m'}: a profile of band {band!r} "
        f"({N} harmonics, an FFT of {M} points over the {2 * np.pi / dw:g} m period, sampled every {h:g} m)",
    )
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * np.pi, N)
    wn = wmin + (np.arange(N) + 0.5) * dw
    amp = np.sqrt(2.0 * p(wn) * dw / p.norm)
    # r(x) = Re( exp(i w0 x) sum_n c_n exp(i n dw x) ); with x = k h and dw h = 2 pi / M
    # the sum is an inverse FFT of length M = 2 pi / (dw h).
    M = int(round(2 * np.pi / (dw * h)))
    if M < N or abs(M * h * dw - 2 * np.pi) > 1e-9:
        raise ValueError(f"dx = {h!r} m is too coarse for this band")
    spec = np.zeros(M, complex)
    spec[:N] = amp * np.exp(1j * phases)
    import scipy.fft  # pocketfft in C++: about 1.5 times numpy's speed at these sizes

    # the sum itself (norm="forward": no 1/M), in place of spec; M is a power of 2, so the
    # sum is bit for bit ifft(spec) * M (a product with a power of 2 is exact), without the
    # two passes over the 2^20 values (D2) that the scaling and unscaling make
    s = scipy.fft.ifft(spec, norm="forward", overwrite_x=True)
    x = k * h
    return np.real(np.exp(1j * wn[0] * x) * s[k % M])


def check_std(std):
    """``std`` as a float [m], or None; ValueError unless it is None or a number in (0, 0.05) m."""
    if std is None:
        return None
    if not (checks.is_number(std) and 0 < std < 0.05):
        raise ValueError(f"std = {std!r} is not allowed; it must be None or a number in (0, 0.05) m")
    return float(std)


def _floor_3(v: float) -> float:
    """``v`` > 0 rounded down to 3 significant digits."""
    e = 10.0 ** (math.floor(math.log10(v)) - 2)
    return math.floor(v / e * (1 - 1e-12)) * e if v > 0 else v  # never above v


def irregularity(band="D1", seed=1, length=None, psd="claus_schiehlen", dx=None, std=None):
    """A random vertical irregularity profile, centred on x = 0.

    Parameters
    ----------
    band : {"D1", "D2"} or (float, float)
        The paper's D1 (wavelengths 3-25 m), D2 (0.05-3 m) or (shortest, longest) [m].
    seed : int
        seed of ``numpy.random.default_rng`` for the phases
    length : float, optional
        [m] profile length (default DEFAULT_LENGTH = 120 m),
        at most PERIOD / 2 = 2048 m
    psd : str or PSD
        see ``PSDS``
    dx : float, optional
        [m] largest sample spacing wanted (default shortest wavelength
        / 8); the spacing used is :func:`grid_spacing`, so that every sample lies on the
        FFT grid of the realisation
    std : float, optional
        [m] target standard deviation of the profile in the band (e.g.
        the standard deviation of longitudinal level of a quality class, railbook.quality):
        the realisation is multiplied by std / rms_analytic, the band RMS of the PSD
        (:func:`band_rms`), i.e. the PSD is scaled so that its band RMS, the expected
        standard deviation of the profile, is ``std``; a finite piece of one realisation
        scatters around it. In (0, 0.05) m; a std that makes |r| exceed
        MAX_PROFILE_AMPLITUDE (0.05 m, the bound of a passage) is refused with the peak and
        the largest std that stays within it (so is an unscaled profile beyond it).

    Returns
    -------
    xarray.DataArray
        named "irregularity" [m], dim "x" [m]; positive is a dip. With ``std``, attrs
        ``rms_analytic`` is the scaled band RMS (= std), ``std_target`` the target and
        ``std_scale`` the factor applied; without, ``std_target`` is "" and ``std_scale`` 1.
    """
    import xarray as xr

    p = get_psd(psd)
    lmin, lmax = band_limits(band)
    check_seed(seed)
    check_std(std)
    L = DEFAULT_LENGTH if length is None else length
    if not checks.is_number(L) or not (0 < L <= PERIOD / 2):
        raise ValueError(f"length = {length!r} is not allowed; it must be a number in (0, {PERIOD / 2:g}] m")
    L = float(L)
    h = lmin / SAMPLES_PER_WAVELENGTH if dx is None else dx
    if not checks.is_number(h) or not (0 < h <= lmin / SAMPLES_PER_WAVELENGTH * (1 + 1e-9)):
        raise ValueError(
            f"dx = {dx!r} is not allowed; it must be > 0 and at most shortest "
            f"wavelength / {SAMPLES_PER_WAVELENGTH} = {lmin / SAMPLES_PER_WAVELENGTH:g} m"
        )
    if dx is None:  # the spacing follows from the band: the band drives the sizes
        driver = f"band = {band!r} (dx = shortest wavelength / {SAMPLES_PER_WAVELENGTH} = {h:g} m)"
    else:
        driver = f"dx = {dx!r} m"
    h = grid_spacing(band, float(h))
    n = half_samples(L, h)
    from .base import limits

    limits.check_memory(
        48.0 * (2 * n + 1),
        f"{driver}: a profile of {f'length = {length!r} m' if length is not None else f'{L:g} m'} "
        f"sampled every {h:g} m ({2 * n + 1} samples)",
    )
    k = np.arange(-n, n + 1)
    x = k * h
    r = _evaluate(band, seed, p, k, h, driver)
    rms = band_rms((lmin, lmax), p)
    scale = 1.0 if std is None else float(std) / rms
    r = r * scale
    i = int(np.argmax(np.abs(r)))
    if abs(r[i]) > MAX_PROFILE_AMPLITUDE:  # a passage would refuse it: refuse it here, named
        peak = float(abs(r[i]))
        largest = _floor_3(rms * scale * MAX_PROFILE_AMPLITUDE / peak)
        what = (
            f"std = {std!r} is not allowed; the profile it gives"
            if std is not None
            else (f"psd = {p.name!r} is not allowed with band {band!r}: the profile")
        )
        raise ValueError(
            f"{what} reaches |r| = {peak:.3g} m at x = {x[i]:g} m, above the "
            f"{MAX_PROFILE_AMPLITUDE:g} m a passage accepts (MAX_PROFILE_AMPLITUDE); for band "
            f"{band!r}, seed {seed} and length {L:g} m it must be at most {largest:g} m"
            + ("" if std is not None else " (scale it with std)")
        )
    name = band if isinstance(band, str) else f"{lmin:g}-{lmax:g} m"
    return xr.DataArray(
        r,
        dims="x",
        coords={"x": ("x", x, {"units": "m", "long_name": "position along the track"})},
        name="irregularity",
        attrs={
            "units": "m",
            "long_name": "vertical irregularity (positive = dip)",
            "band": name,
            "wavelength_min": lmin,
            "wavelength_max": lmax,
            "seed": int(seed),
            "psd": p.name,
            "rms_analytic": rms * scale,
            "std_target": "" if std is None else float(std),
            "std_scale": scale,
        },
    )


#: largest seed: realisations are labelled by their seed, stored as a 32-bit netCDF integer
MAX_SEED = 2**31 - 1


def check_seed(seed):
    """A seed of numpy.random.default_rng: an integer in [0, MAX_SEED]."""
    if (
        isinstance(seed, (bool, np.bool_))
        or not isinstance(seed, (int, np.integer))
        or not 0 <= seed <= MAX_SEED
    ):
        raise ValueError(
            f"seed = {seed!r} is not allowed; it must be an integer in [0, {MAX_SEED}] "
            "(2**31 - 1: results store the seed as a 32-bit integer)"
        )


def profile_psd(r, psd="claus_schiehlen", segment_length=None):
    """One-sided PSD of a profile by Welch's method, in the units of the given analytic PSD.

    Parameters
    ----------
    r : xarray.DataArray
        profile [m] with uniformly spaced dim "x" [m]
    psd : str or PSD
        sets the normalisation (the returned values compare with psd(Omega))
    segment_length : float, optional
        [m] Welch segment length (default: length / 8)

    Returns
    -------
    xarray.DataArray
        PSD estimate, dim "wavenumber" [rad/m]
    """
    import scipy.signal
    import xarray as xr

    p = get_psd(psd)
    x = np.asarray(r["x"].values, float)
    dx = float(x[1] - x[0])
    if not np.allclose(np.diff(x), dx, rtol=1e-6):
        raise ValueError("r: positions 'x' must be uniformly spaced for a Welch estimate")
    nper = int((segment_length or (x[-1] - x[0]) / 8) / dx)
    f, S = scipy.signal.welch(
        np.asarray(r.values, float),
        fs=1.0 / dx,
        nperseg=nper,
        window="hann",
        detrend="constant",
        scaling="density",
    )
    # S per unit cyclic wavenumber [m^2/(1/m)]; variance = int S df = int S/(2pi) dOmega
    omega = 2 * np.pi * f
    est = S / (2 * np.pi) * p.norm
    return xr.DataArray(
        est[1:],
        dims="wavenumber",
        coords={
            "wavenumber": ("wavenumber", omega[1:], {"units": "rad/m", "long_name": "angular wavenumber"})
        },
        name="psd",
        attrs={"units": p.units, "long_name": f"PSD estimate ({p.name} normalisation)"},
    )


# --- measured profiles from CSV files ---------------------------------------------------
#: byte order marks a profile CSV may start with, and the encoding each announces
_PROFILE_BOMS = (
    (b"\xef\xbb\xbf", "utf-8"),
    (b"\xff\xfe\x00\x00", "utf-32-le"),
    (b"\x00\x00\xfe\xff", "utf-32-be"),
    (b"\xff\xfe", "utf-16-le"),
    (b"\xfe\xff", "utf-16-be"),
)
#: delimiters read_profile detects, in the order ties are broken (" ": any run of blanks)
PROFILE_DELIMITERS = ("\t", ";", ",", " ")
#: memory to read a CSV, per byte of the file: its bytes, its text, its lines and the rows
#: as Python floats (a bound for railbook.limits, measured ~8 on a 20 000-row file) [1]
_CSV_MEMORY_PER_BYTE = 12.0
#: lines looked at to detect the delimiter (header lines included)
_DETECT_LINES = 1000


def _profile_text(path):
    """(the path as given, the file's text, how numpy can read the file itself): decoded,
    BOM removed, every line ending "\\n"; the last is (Path, encoding) for a UTF-8 file
    with "\\n" line endings (the text is then what numpy decodes), else None."""
    import os
    import stat

    from .base.files import as_path
    from .base.limits import check_memory

    p = as_path(path, "path")
    shown = os.fspath(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise ValueError(f"path = {shown!r} is not allowed; no such file") from None
    except OSError as exc:
        raise ValueError(f"path = {shown!r} is not allowed; {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"path = {shown!r} is not allowed; it is a folder, not a CSV file")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"path = {shown!r} is not allowed; it is not a regular file")
    check_memory(_CSV_MEMORY_PER_BYTE * st.st_size, f"reading the profile {shown!r} ({st.st_size} bytes)")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ValueError(
            f"path = {shown!r} is not allowed; it cannot be read ({exc.strerror or exc})"
        ) from None
    source = None
    for bom, encoding in _PROFILE_BOMS:
        if data.startswith(bom):
            if encoding == "utf-8":
                source = (p, "utf-8-sig")
            try:
                text = data[len(bom) :].decode(encoding)
            except UnicodeDecodeError as exc:
                raise ValueError(
                    f"{shown}: it starts with a {encoding.upper()} byte order mark but is not valid "
                    f"{encoding.upper()} (byte {exc.start + len(bom)}); save it as UTF-8 CSV"
                ) from None
            break
    else:
        if b"\x00" in data:
            raise ValueError(
                f"{shown}: it holds NUL bytes, so it is not a UTF-8 text file (UTF-16 without a byte "
                "order mark, or a binary file?); save it as UTF-8 CSV"
            )
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = data[: exc.start].count(b"\n") + 1
            raise ValueError(
                f"{shown}, line {line}: byte {data[exc.start]:#04x} is not UTF-8 (the file looks "
                "Latin-1 / Windows-1252 encoded); save it as UTF-8 (or plain ASCII) CSV"
            ) from None
        source = (p, "utf-8")
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
        source = None
    return shown, text, source


def _profile_lines(path):
    """(the path as given, the file's lines): decoded, BOM removed, any line ending."""
    shown, text, _ = _profile_text(path)
    return shown, text.split("\n")


class _Lines:
    """The lines of a text, ``text.split("\\n")`` made one at a time (as many as are read)."""

    def __init__(self, text: str):
        self.text = text

    def __iter__(self):
        t, start = self.text, 0
        while True:
            end = t.find("\n", start)
            if end < 0:
                yield t[start:]
                return
            yield t[start:end]
            start = end + 1


#: characters after which the fast path of read_profile leaves a file to the line-by-line
#: one: blanks other than space and tab (str.split and str.strip take them as blanks, numpy
#: does not), quotes (stripped line by line)
_NOT_FAST = ("\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x1f", '"', "'")


def _first_row(text: str, delimiter: str, decimal: str, columns):
    """(line number, offset in text, header lines) of the first row of numbers, or None."""
    start, i, header = 0, 0, 0
    while start <= len(text):
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        i += 1
        line = text[start:end]
        s = line.strip()
        if s and not s.startswith("#"):
            if _csv_row(line, delimiter, decimal, columns)[0] is not None:
                return i, start, header
            header += 1
        start = end + 1
    return None


def _read_fast(text: str, source, delimiter: str, decimal: str, columns):
    """The fast path of read_profile for a clean block of data (every line after the header
    a row of numbers, ASCII, unquoted): (header lines, line of the first row, x, r) as the
    line-by-line path reads them, or None where that path is needed. numpy's parser accepts
    a subset of what float() does and rounds alike (correctly); it skips empty lines and
    refuses blank ones, so a row count that is not the number of lines hands the file back.

    Parameters
    ----------
    text : str  the file's text (_profile_text)
    source : (Path, encoding) or None  the file, where numpy can read it itself
    delimiter, decimal : str
    columns : (int, int)
    """
    import io
    import warnings

    first = _first_row(text, delimiter, decimal, columns)
    if first is None:
        return None
    line0, offset, header = first
    end = len(text)
    while end > offset and text[end - 1].isspace():  # blank lines and blanks at the end
        end -= 1
    if not text.isascii() and not text[offset:end].isascii():
        return None
    if any(0 <= text.find(c, offset, end) for c in _NOT_FAST):
        return None
    n = text.count("\n", offset, end) + 1
    if n < 4:  # the line-by-line path's message
        return None
    if decimal == ",":
        data = text[offset:end]
        if "." in data:  # a dot in a decimal-comma file: the line-by-line path's error
            return None
        source, fh = None, io.StringIO(data.replace(",", "."))
    elif source is None:
        fh = io.StringIO(text[offset:end])
    try:
        with warnings.catch_warnings():  # numpy's note on max_rows and empty lines
            warnings.simplefilter("ignore", UserWarning)
            a = np.loadtxt(
                fh if source is None else source[0],
                delimiter=None if delimiter == " " else delimiter,
                usecols=columns,
                comments=None,
                quotechar=None,
                dtype=float,
                ndmin=2,
                **({} if source is None else {"skiprows": line0 - 1, "max_rows": n, "encoding": source[1]}),
            )
    except ValueError:
        return None
    if a.shape[0] != n:  # an empty line skipped
        return None
    return header, line0, np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1])


def _csv_fields(line: str, delimiter: str) -> list:
    """The fields of one CSV line (" ": split at runs of blanks; quotes honoured)."""
    if delimiter == " ":
        return line.split()
    if '"' in line:
        import csv

        return next(csv.reader([line], delimiter=delimiter, skipinitialspace=True), [])
    return line.split(delimiter)


def _csv_number(field: str, decimal: str):
    """The number a CSV field holds (quotes and blanks stripped), or None."""
    t = field.strip()
    if len(t) >= 2 and t[0] == t[-1] and t[0] in "\"'":
        t = t[1:-1].strip()
    if decimal == ",":
        if "." in t:  # a dot in a decimal-comma file would be a thousands separator
            return None
        t = t.replace(",", ".", 1)
    try:
        return float(t)
    except ValueError:
        return None


def _csv_row(line: str, delimiter: str, decimal: str, columns):
    fields = _csv_fields(line, delimiter)
    if len(fields) <= max(columns):
        return None, fields
    values = [_csv_number(fields[c], decimal) for c in columns]
    return (None if any(v is None for v in values) else values), fields


def _content(lines):
    """(line number, line) of the lines that are neither blank nor a # comment."""
    for i, line in enumerate(lines, 1):
        s = line.strip()
        if s and not s.startswith("#"):
            yield i, line


def _detect_delimiter(lines, decimal: str, columns):
    """The delimiter whose split gives numbers in the columns on the most lines, or None."""
    import itertools

    best, best_score = None, None
    for d in PROFILE_DELIMITERS:
        if d == decimal:
            continue
        first, good, seen = None, 0, 0
        for i, line in itertools.islice(_content(lines), _DETECT_LINES):
            values, _ = _csv_row(line, d, decimal, columns)
            if first is None:
                if values is not None:
                    first, good = i, 1
                continue
            seen += 1
            good += values is not None
            if seen >= 20:
                break
        if first is None:
            continue
        score = (good / (seen + 1), -first)
        if best_score is None or score > best_score:
            best, best_score = d, score
    return best


def _read_lines(shown: str, lines, d: str, decimal: str, columns, what: str):
    """The line-by-line path of read_profile: (header lines, line number of data row k as
    a function of k, x, r), each error naming its line."""
    line_no, xs, rs = [], [], []
    header = 0
    for i, line in _content(lines):
        values, fields = _csv_row(line, d, decimal, columns)
        if values is None:
            if not line_no:  # before the first row of numbers: a header line
                header += 1
                continue
            if len(fields) <= max(columns):
                raise ValueError(
                    f"{shown}, line {i}: {len(fields)} column(s) with delimiter {d!r} "
                    f"({line.strip()[:60]!r}); {what} are needed"
                )
            c = next(c for c in columns if _csv_number(fields[c], decimal) is None)
            hint = " (a decimal comma? pass decimal=',')" if decimal == "." and "," in fields[c] else ""
            raise ValueError(f"{shown}, line {i}: {fields[c].strip()!r} in column {c} is not a number{hint}")
        line_no.append(i)
        xs.append(values[0])
        rs.append(values[1])
    if not xs:
        raise ValueError(f"{shown}: no line holds numbers in {what} with delimiter {d!r}")
    if len(xs) < 4:
        raise ValueError(f"{shown}: {len(xs)} row(s) of numbers; at least 4 are needed, with {what}")
    return header, line_no.__getitem__, xs, rs


def read_profile(path, units="m", band=None, x_column=0, r_column=1, delimiter=None, decimal="."):
    """Read a measured profile from a CSV file of position and irregularity.

    Robust to what spreadsheets and recording cars write: a UTF-8 (or UTF-16/32) byte order
    mark, Windows or old-Mac line endings, any number of leading header lines (every line
    before the first row with numbers in both columns), blank and ``#`` comment lines,
    quoted numbers, and comma, semicolon, tab or blank delimiters (detected unless given).
    Errors name the file and its line number (counted from 1, header lines included).

    Parameters
    ----------
    path : str or os.PathLike
        [path] the CSV file (UTF-8, ASCII, or UTF-16/32 with a byte
        order mark; Latin-1 is refused with a clear message: save the file as UTF-8)
    units : {"m", "mm"}
        units of the irregularity column (positions are in metres). An
        irregularity above 0.05 m (railbook.case.MAX_PROFILE_AMPLITUDE) is refused: read as
        metres, millimetres look like that
    band : optional
        band the profile is meant for: its spacing must give at least
        SAMPLES_PER_WAVELENGTH samples per shortest wavelength
    x_column, r_column : int
        column indices of x [m] and the irregularity [units], from 0
    delimiter : {None, ",", ";", "\\t", " "} or another single character
        None: detected
        from the first lines (PROFILE_DELIMITERS); " ": any run of blanks
    decimal : {".", ","}
        decimal separator ("," for files from spreadsheets set to
        Spanish, German, French...; then "," cannot be the delimiter)

    Returns
    -------
    xarray.DataArray
        named "irregularity" [m], dim "x" [m]; attrs band "measured", source (the path),
        header_lines (lines skipped before the data)
    """
    import xarray as xr

    scale = {"m": 1.0, "mm": 1e-3}
    if not isinstance(units, str) or units not in scale:
        raise ValueError(f"units = {units!r} is not allowed; it must be 'm' or 'mm'")
    for name, c in (("x_column", x_column), ("r_column", r_column)):
        if isinstance(c, (bool, np.bool_)) or not isinstance(c, (int, np.integer)) or c < 0:
            raise ValueError(
                f"{name} = {c!r} is not allowed; it must be an integer >= 0 (0 is the first column)"
            )
    if x_column == r_column:
        raise ValueError(
            f"r_column = {r_column!r} is not allowed; it must differ from x_column = {x_column!r}"
        )
    if not isinstance(decimal, str) or decimal not in (".", ","):
        raise ValueError(f"decimal = {decimal!r} is not allowed; it must be '.' or ','")
    if delimiter is not None and (
        not isinstance(delimiter, str)
        or len(delimiter) != 1
        or delimiter in "0123456789+-.eE\"'\n\r"
        or delimiter == decimal
    ):
        raise ValueError(
            f"delimiter = {delimiter!r} is not allowed; it must be None (detected), ',', ';', '\\t', "
            "' ' (any run of blanks) or another single character that is not part of a number"
            + (f" nor the decimal separator {decimal!r}" if delimiter == decimal else "")
        )
    lmin = band_limits(band)[0] if band is not None else None
    columns = (int(x_column), int(r_column))
    shown, text, source = _profile_text(path)
    lines = _Lines(text)  # made as they are read
    what = f"columns {x_column} (x [m]) and {r_column} (irregularity [{units}])"
    d = delimiter if delimiter is not None else _detect_delimiter(lines, decimal, columns)
    if d is None:
        hint = ""
        if decimal == "." and _detect_delimiter(lines, ",", columns) is not None:
            hint = "; the numbers look like they use a decimal comma: pass decimal=','"
        raise ValueError(
            f"{shown}: no line holds numbers in {what} with any delimiter "
            f"({', '.join(repr(c) for c in PROFILE_DELIMITERS)}){hint}"
        )
    fast = _read_fast(text, source, d, decimal, columns)
    if fast is not None:  # a clean file: numpy reads it, every row on its own line
        header, line0, xs, rs = fast

        def line_of(k):
            return line0 + k

    else:
        header, line_of, xs, rs = _read_lines(shown, text.split("\n"), d, decimal, columns, what)
    del text, lines
    x = np.asarray(xs, dtype=float)
    r = np.asarray(rs, dtype=float) * scale[units]
    bad = np.flatnonzero(~np.isfinite(x) | ~np.isfinite(r))
    if len(bad):
        k = int(bad[0])
        raise ValueError(
            f"{shown}, line {line_of(k)}: data row {k + 1} holds NaN or an infinite value "
            f"(x = {float(xs[k])!r}, irregularity = {float(rs[k])!r}); every position and irregularity "
            f"must be finite"
        )
    dx = np.diff(x)
    if np.any(dx <= 0):
        k = int(np.flatnonzero(dx <= 0)[0])
        reverse = " (they decrease throughout: reverse the rows)" if np.all(dx < 0) else ""
        raise ValueError(
            f"{shown}: positions must increase strictly; x = {float(x[k + 1])!r} m follows "
            f"x = {float(x[k])!r} m (lines {line_of(k)} and {line_of(k + 1)}){reverse}"
        )
    if lmin is not None and dx.max() > lmin / SAMPLES_PER_WAVELENGTH * (1 + 1e-9):
        raise ValueError(
            f"{shown}: spacing up to {dx.max():g} m is too coarse for band {band!r}: "
            f"at most shortest wavelength / {SAMPLES_PER_WAVELENGTH} = "
            f"{lmin / SAMPLES_PER_WAVELENGTH:g} m"
        )
    k = int(np.argmax(np.abs(r)))
    if abs(r[k]) > MAX_PROFILE_AMPLITUDE:
        if units == "m" and abs(r[k]) * 1e-3 <= MAX_PROFILE_AMPLITUDE:
            why = "the values look like millimetres: pass units='mm'"
        else:
            why = f"check r_column = {r_column} and units = {units!r}"
        raise ValueError(
            f"{shown}, line {line_of(k)}: an irregularity of {float(rs[k]):g} {units} is not plausible; "
            f"a profile is at most {MAX_PROFILE_AMPLITUDE:g} m = {MAX_PROFILE_AMPLITUDE * 1e3:g} mm; {why}"
        )
    return xr.DataArray(
        r,
        dims="x",
        coords={"x": ("x", x, {"units": "m", "long_name": "position along the track"})},
        name="irregularity",
        attrs={
            "units": "m",
            "long_name": "vertical irregularity (positive = dip)",
            "band": "measured",
            "source": shown,
            "header_lines": header,
        },
    )
