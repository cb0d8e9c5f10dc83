"""The options of a passage, written once.

:data:`OPTIONS` is the one table of what a passage can be asked for: each :class:`Option`
has its name, default, numpydoc type and description (with units), the check that its value
gets before anything is computed, and how the command line takes it. Every entry point is
derived from it:

- :func:`railbook.simulate` and :func:`railbook.make_case` take every option with its name
  and default (:func:`passage_signature` writes their signature and the Parameters section of
  their docstring);
- :func:`railbook.sweep` takes every option too; a list of values adds a dimension named
  after the option (``tracks``, ``profiles``, ``speeds``, ``seeds`` are its plural names for
  track, profile, speed and seed);
- the command line's flags of ``railbook simulate`` and ``railbook sweep`` (railbook.cli);
- the explorer's controls (railbook.explorer).

An option whose single value is itself a list (``wheel_defects``, a list of flats) adds a
sweep dimension only when given a list of such lists.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from .base import checks
from .base.defaults import ELEMENTS_PER_BAY, PROFILES, SPEED_RANGE, STEPS_PER_PERIOD


@dataclass(frozen=True)
class Option:
    """One option of a passage.

    Attributes
    ----------
    name : str
    default : the default value
    type : str  numpydoc type text
    doc : str  what it is, with its unit in brackets
    check : callable  value -> value as the case keeps it, or ValueError naming the option
        (checks that need other options are done by railbook.case.make_case)
    positional : bool  positional-or-keyword in simulate (the first seven, as railbook 0.1)
    listed : bool  a single value is itself a list (a sweep dimension is a list of lists)
    cli : str or None  the command-line flag ("" : derived from the name; None: not offered)
    cli_help : str  extra words for the flag's help
    """

    name: str
    default: object
    type: str
    doc: str
    check: Callable
    positional: bool = False
    listed: bool = False
    cli: str | None = ""

    @property
    def flag(self) -> str | None:
        """The command-line flag, e.g. ``--elements-per-bay``."""
        if self.cli is None:
            return None
        return self.cli or "--" + self.name.replace("_", "-")


def _track(value):
    from .parameter_files import load_track

    return load_track(value)


def _vehicle(value):
    from .parameter_files import load_vehicle

    if isinstance(value, (list, tuple)):
        if not value:
            checks.refuse(
                "vehicle", value, "a name, path or Vehicle, or a non-empty list of them (one per car)"
            )
        return tuple(load_vehicle(v) for v in value)
    return load_vehicle(value)


def _model(value):
    from .vehicle import check_model

    return check_model(value)


def check_speed(speed) -> float:
    """A speed in SPEED_RANGE [km/h] (numpy scalars accepted)."""
    lo, hi = SPEED_RANGE
    allowed = f"a number in [{lo:g}, {hi:g}] km/h (the range the model is meant for)"
    return checks.number("speed", speed, "km/h", allowed, lo=lo, hi=hi, unit_with_value=True)


def _profile(value):
    import xarray as xr

    if isinstance(value, str):
        return checks.choice("profile", value, PROFILES)
    if isinstance(value, xr.DataArray):
        return value  # checked against the run by railbook.case.sampled_profile
    raise ValueError(
        f"profile = {type(value).__name__} is not allowed; it must be one of {', '.join(PROFILES)} or a "
        "1-D xarray.DataArray with dim 'x' [m]"
    )


def _seed(value):
    from .irregularity import check_seed

    check_seed(value)
    return int(value)


def _contact(value):
    from .contact import LAWS

    return checks.choice("contact", value, LAWS)


def _cars(value):
    return checks.integer("cars", value, 1, 64, "an integer from 1 to 64")


def _defects(value):
    from .defects import check_defects

    return check_defects(value)


def _dt(value):
    if value is None:
        return None
    return checks.number(
        "dt", value, "s", "> 0 (or None: the default)", lo=0.0, lo_open=True, unit_with_value=True
    )


def _epb(value):
    from .track import check_elements_per_bay

    return None if value is None else check_elements_per_bay(value)


def _psd(value):
    from .irregularity import get_psd

    return get_psd(value).name


def _position(name):
    def check(value):
        return None if value is None else checks.number(name, value, "m", "a finite number")

    return check


def _track_length(value):
    return (
        None
        if value is None
        else checks.number("track_length", value, "m", "None or a finite number > 0", lo=0.0, lo_open=True)
    )


def _element_correction(value):
    return checks.boolean("element_correction", value)


def _steps_per_period(value):
    return checks.integer("steps_per_period", value, 2, None, "an integer >= 2")


def _run_in(value):
    if isinstance(value, str) and value == "auto":
        return value
    return checks.number(
        "run_in",
        value,
        "m",
        '"auto" or a distance in [0, 5000] (0: the paper\'s static start)',
        lo=0.0,
        hi=5000.0,
    )


def _contact_input(value):
    return checks.choice("contact_input", value, ("auto", "trajectory", "profile"))


def _window(value):
    if value is None or (isinstance(value, str) and value == "auto"):
        return value
    return checks.number(
        "window", value, "m", 'None (the whole route), "auto" or a margin in [5, 500]', lo=5.0, hi=500.0
    )


#: the options of a passage, in the order of simulate's signature
OPTIONS = (
    Option(
        "track", "ballast", "str, Path, Track", "bundled name, TOML path or Track", _track, positional=True
    ),
    Option(
        "model",
        "quarter_bogie",
        '{"half_axle", "quarter_bogie", "eighth_vehicle", "bogie", "car"}',
        "vehicle model: the paper's 1 to 3 DOF models, two quarter bogies, or the full 10-DOF car",
        _model,
        positional=True,
    ),
    Option("speed", 360.0, "float", "[km/h] train speed", check_speed, positional=True),
    Option(
        "profile",
        "D1",
        '{"D1", "D2", "smooth"} or xarray.DataArray',
        "rail irregularity: the paper's bands, none, or a profile [m] with dim 'x' [m]",
        _profile,
        positional=True,
    ),
    Option(
        "seed",
        1,
        "int",
        "realisation of a random profile (the same rail on every track and speed)",
        _seed,
        positional=True,
    ),
    Option(
        "contact",
        "linear",
        '{"linear", "hertz"}',
        "contact law: linearised Hertz (k_H) or nonlinear Hertz",
        _contact,
        positional=True,
    ),
    Option(
        "vehicle",
        "hs17t",
        "str, Path or Vehicle, or a list of them",
        "vehicle parameter set, or one per car of a train",
        _vehicle,
        positional=True,
        listed=False,
    ),
    Option(
        "cars",
        1,
        "int",
        "number of cars of a train of model 'car' (a list of vehicles sets it); the cars are coupled "
        "only through the track",
        _cars,
    ),
    Option(
        "wheel_defects",
        (),
        "list of railbook.WheelFlat",
        "wheel flats (railbook.wheel_flat(...)); wheels counted from 0, the leading wheel",
        _defects,
        listed=True,
        cli="--wheel-flat",
    ),
    Option(
        "dt",
        None,
        "float or None",
        "[s] time step (default railbook.base.defaults.DT = 50 us, or finer if the profile or a "
        "defect needs it)",
        _dt,
    ),
    Option(
        "elements_per_bay",
        None,
        "int or None",
        f"rail elements per sleeper bay, even (default {ELEMENTS_PER_BAY}, from the convergence study)",
        _epb,
    ),
    Option("psd", "claus_schiehlen", "str", "PSD of random profiles (railbook.irregularity.PSDS)", _psd),
    Option(
        "x_start",
        None,
        "float or None",
        "[m] position of the vehicle's reference point (the middle of its wheel span) at the start; "
        "default -40 m, and for a car or train 40 m plus half its wheel span before the centre, so "
        "that every wheel runs from -40 m",
        _position("x_start"),
    ),
    Option(
        "x_end",
        None,
        "float or None",
        "[m] the same at the end (default +40 m, or more for a car or train)",
        _position("x_end"),
    ),
    Option(
        "track_length",
        None,
        "float or None",
        "[m] model length; default the track's, lengthened by whole bays (5 m of free rail beyond "
        "the outermost wheel) when the wheels would not stay on it",
        _track_length,
    ),
    Option(
        "element_correction",
        True,
        "bool",
        "add the exact local flexibility of the loaded rail element (docs/model.md); False only to "
        "show what node interpolation alone does",
        _element_correction,
    ),
    Option(
        "contact_input",
        "auto",
        '{"auto", "trajectory", "profile"}',
        "what drives the contact spring: the path of the centre of a rigid wheel rolling over the rail "
        'and its flats (railbook.trajectory), "trajectory"; the rail profile plus the flats\' outlines, '
        '"profile" (0.2\'s input, the paper\'s); "auto": "trajectory" with wheel flats or a local rail '
        'defect, else "profile"',
        _contact_input,
    ),
    Option(
        "run_in",
        "auto",
        '"auto" or float',
        "[m] distance run before x_start on the irregular rail (ramped in over its first 5 m) so that the "
        'passage from x_start is stationary; results are kept from x_start on. "auto": from the decay of '
        "the vehicle's slow modes on a random profile (D1, D2; railbook.run_in), 0 on a smooth or sampled "
        "rail; 0: the paper's passage (a static start at x_start)",
        _run_in,
    ),
    Option(
        "window",
        "auto",
        'None, "auto" or float',
        "the model holds only a window around the train, moving with it (railbook.window): None the whole "
        'route at once (0.2\'s way), "auto" (default) a margin of 20 m of track beyond the outermost wheels '
        "before an absorbing zone (the whole route where a window would hold 70 % of it or more, as on the "
        "paper's models), or that margin [m]",
        _window,
    ),
    Option(
        "steps_per_period",
        STEPS_PER_PERIOD,
        "int",
        "time steps per period of the highest frequency that matters: the bound a given dt is "
        "checked against",
        _steps_per_period,
    ),
)
BY_NAME = {o.name: o for o in OPTIONS}
#: sweep dimensions with plural argument names
PLURAL = {"track": "tracks", "profile": "profiles", "speed": "speeds", "seed": "seeds"}


def signature(names=None) -> inspect.Signature:
    """The signature of a function taking the options ``names`` (default: all), the
    positional ones first as simulate has them."""
    params = []
    for o in OPTIONS:
        if names is not None and o.name not in names:
            continue
        kind = inspect.Parameter.POSITIONAL_OR_KEYWORD if o.positional else inspect.Parameter.KEYWORD_ONLY
        params.append(inspect.Parameter(o.name, kind, default=o.default))
    return inspect.Signature(params)


def parameter_docs(names=None, indent: str = "") -> str:
    """The numpydoc Parameters entries of the options ``names`` (default: all)."""
    out = []
    for o in OPTIONS:
        if names is None or o.name in names:
            out.append(f"{indent}{o.name} : {o.type}")
            out.append(f"{indent}    {o.doc}")
    return "\n".join(out)


def passage_signature(func):
    """Decorator: give ``func(*args, **kwargs)`` the options' signature and document them.

    The docstring's ``{options}`` placeholder is replaced by the Parameters entries; the
    function receives the arguments bound to the signature with the defaults applied
    (a dict, as keyword arguments).
    """
    sig = signature()

    def wrapper(*args, **kwargs):
        try:
            bound = sig.bind(*args, **kwargs)
        except TypeError as exc:
            raise TypeError(f"{func.__name__}(): {exc}") from None
        bound.apply_defaults()
        return func(**bound.arguments)

    wrapper.__name__ = func.__name__
    wrapper.__qualname__ = func.__qualname__
    wrapper.__module__ = func.__module__
    wrapper.__wrapped__ = func
    wrapper.__signature__ = sig
    wrapper.__doc__ = inspect.cleandoc(func.__doc__ or "").replace("{options}", parameter_docs())
    return wrapper


def check(options: dict) -> dict:
    """Each option's own check (before the ones that need several options): a new dict."""
    unknown = set(options) - set(BY_NAME)
    if unknown:
        raise TypeError(
            f"unknown option(s) {', '.join(sorted(unknown))}; the options are {', '.join(BY_NAME)}"
        )
    return {name: BY_NAME[name].check(value) for name, value in options.items()}
