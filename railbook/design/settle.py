"""Settlement that changes the track: traffic, dynamics and settlement in a closed loop.

:func:`settle` follows a line's supports as they settle under traffic (:func:`traffic`, one or
several types), by one of the laws of :mod:`railbook.design.settlement`, over ``days``
(docs/model.md, "Settlement"). The closed loop (``feedback=True``; Nielsen & Li 2018's
iterative procedure):

1. **dynamics**: every traffic type runs over the line as it is now (railbook.simulate,
   ``window="auto"``): its voids (the sleepers that hang, ``Line.with_gaps``) and the rail's
   settled profile added to the traffic's random one; the peak support force of one axle
   passage at every sleeper is the envelope of the simulated car's wheels (one car stands for
   its train: ``traffic(simulated_cars=1)``; the train's axles count the cycles);
2. **force the law sees**: that dynamic peak plus the support's static share of the track's
   own weight (railbook's dynamics carry no gravity, so the two add);
3. **step** (railbook.design.settle_step): the number of days is chosen so that the largest
   settlement increment over the sleepers is ``max_increment`` (bisected: every law's
   settlement grows with the cycles), the last step ending at ``days``; the law's incremental
   interface gives the increment, under the forces of the step's end as the track's statics
   predicts them (linearly implicit, ``scheme="implicit"``) or of its start (explicit);
   a step whose next passage departs from the forces predicted by more than
   ``max_force_change`` is taken again, shorter; ``max_step`` bounds the days of a step too;
4. **track**: the sleepers' supports are lowered by their settlement and the track's rest
   state under its own weight found on unilateral supports (railbook.design.settled_track):
   where a sleeper cannot reach its support it hangs, with a gap; the rail's rest deflection
   change is its new vertical profile. Back to 1.

``feedback=False`` computes the forces once on the initial line (the one-way method, as ROSE
does) and accumulates them with the same steps; the geometry (gaps, rail level) is still
reported. Every finished step is kept in ``cache`` (one file per step, written atomically):
a rerun with the same arguments continues from the last one and gives the same result.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import io
import json
import math
import sys
import time
import warnings
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._version import __version__
from ..base import checks, files
from ..base.defaults import ELEMENTS_PER_BAY, MAX_PROFILE_AMPLITUDE, PROFILES
from ..line import Line
from ..parameter_files import list_tracks
from ..parameters import Track, Vehicle, as_dict
from . import settlement as _laws
from .settle_step import SCHEMES, Sensitivity, force_change, step
from .settled_track import SettledTrack, clipped, fed_profile, random_profile

__all__ = ["Traffic", "peak_support_forces", "settle", "traffic"]

#: axles of a car (per rail: the wheels of model "car"), which count a train's cycles
AXLES_PER_CAR = 4
#: the default bound on the largest settlement increment of a step [m]
MAX_INCREMENT = 0.5e-3
#: the default bound on how far the next passage's peak support forces depart from those the
#: step predicted, relative to their mean (a larger change rejects the step, taken again with
#: a smaller bound, down to MIN_BOUND x max_increment; the next step's bound aims at SAFETY x
#: the allowed change; a change that a step of half the bound or less leaves above JUMP x
#: itself is a jump, and taken)
MAX_FORCE_CHANGE, MIN_BOUND, SAFETY, JUMP = 0.1, 1.0 / 64, 0.8, 0.7
#: the most trains a day of a traffic type [1/day] (one every 9 s: beyond any line's capacity)
MAX_PER_DAY = 1.0e4
#: what is flagged in every result (docs/model.md, "Settlement")
FLAGGED = (
    "one simulated car stands for its train (the train's axles count the cycles, each at the "
    "car's envelope); supports in contact at rest are bonded in the dynamics (those that have "
    "hung stay unilateral, without their preload, until they carry half their share of the "
    "weight again); settlement lowers "
    "the uppermost support spring's surface; the settled profile is fed relative to its mean where "
    "the train starts; the laws' defaults are not verified (railbook.design.settlement); next to "
    "a change of support, where sleepers hang, once the impacts on the hanging sleepers start "
    "the default step controls are not converged and overestimate the largest settlement "
    "(docs/model.md, Settlement: at the junction of a 200 m ballast -> Rheda 2000 line under 100 "
    "trains a day, from one state at day 24, 15.8 mm at day 34 where fixed steps of 2 trains "
    "down to a quarter of one give 11.55-12.02 mm; tighter controls scatter, 17-31 mm at day "
    "100; the open ballast the same to 0.01 mm): a study of that settlement needs fixed steps of "
    "at most 2 trains (max_step = 2 / per_day, max_force_change=None); before the impacts start, "
    "the settlement is converged"
)


# --- traffic -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Traffic:
    """One traffic type: a train, its speed and how many run a day (see :func:`traffic`)."""

    name: str
    vehicle: Vehicle
    model: str
    cars: int
    speed: float
    per_day: float
    profile: str
    seed: int
    contact: str
    psd: str
    simulated_cars: int
    profile_std: float | None = None

    @property
    def axles(self) -> int:
        """Axles of a train (per rail: one axle is one wheel of model "car")."""
        return self.cars * AXLES_PER_CAR

    @property
    def cycles_per_day(self) -> float:
        """Axle passes a day [1/day]."""
        return self.per_day * self.axles

    def options(self) -> dict:
        """The options of railbook.simulate for this traffic (but track and profile)."""
        return dict(
            model=self.model,
            speed=self.speed,
            seed=self.seed,
            contact=self.contact,
            vehicle=self.vehicle,
            cars=self.simulated_cars,
            psd=self.psd,
            # moving windows: a step changes only the voids' depths (their factorisations stay,
            # railbook.window) and which sleepers hang (the windows holding them are assembled
            # anew); 200 m, a car, no void: 0.35 s a passage against 0.62 s on the whole line
            window="auto",
        )

    def record(self) -> dict:
        return {
            **{f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "vehicle"},
            "vehicle": as_dict(self.vehicle),
        }


def traffic(
    vehicle="hs17t",
    model="car",
    cars=8,
    speed=300.0,
    per_day=60,
    profile="D1",
    seed=1,
    contact="linear",
    psd="claus_schiehlen",
    simulated_cars=1,
    name=None,
    profile_std=None,
) -> Traffic:
    """A traffic type for :func:`settle`; every argument is checked here.

    Parameters
    ----------
    vehicle : str, Path or Vehicle  the cars' parameter set
    model : str  the vehicle model simulated (railbook.vehicle.MODELS; "car": the full car)
    cars : int  cars of a train, 1 to 64: the train has cars x 4 axles, its cycles
    speed : float  [km/h]
    per_day : float  [1/day]  trains a day, > 0
    profile : {"D1", "D2", "smooth"}  the rail's random irregularity before any settlement
    seed : int  its realisation
    contact : {"linear", "hertz"}
    psd : str  the profile's PSD (railbook.irregularity.PSDS)
    simulated_cars : int  cars simulated for the forces (1: one car stands for its train), at
        most ``cars``; more than 1 with model "car" only
    name : str, optional  default: the vehicle's name, speed and trains a day
    profile_std : float, optional  [m]  the random profile scaled to this standard deviation in
        its band (``railbook.irregularity(..., std=...)``; e.g. a quality class's,
        railbook.design.quality.class_std); default: the PSD's own amplitude

    Returns
    -------
    Traffic
    """
    from ..contact import LAWS
    from ..irregularity import check_seed, get_psd
    from ..options import check_speed
    from ..parameter_files import load_vehicle
    from ..vehicle import check_cars, check_model, vehicle_model

    veh = load_vehicle(vehicle)
    model = check_model(model)
    cars = checks.integer("cars", cars, 1, 64, "an integer from 1 to 64 (cars of a train)")
    speed = check_speed(speed)
    per_day = checks.number(
        "per_day",
        per_day,
        "1/day",
        f"a finite number > 0 and <= {MAX_PER_DAY:g} (trains a day, one every 9 s at most; a traffic "
        "type without trains settles nothing)",
        lo=0.0,
        lo_open=True,
        hi=MAX_PER_DAY,
    )
    checks.choice("profile", profile, PROFILES)
    check_seed(seed)
    checks.choice("contact", contact, LAWS)
    psd = get_psd(psd).name
    if profile_std is not None:
        if profile == "smooth":
            checks.refuse("profile_std", profile_std, 'None with profile = "smooth" (a smooth rail has none)')
        allowed = "None or a number in (0, 0.05) m (the profile's standard deviation in its band)"
        profile_std = checks.number(
            "profile_std", profile_std, "m", allowed, lo=0.0, hi=0.05, lo_open=True, hi_open=True
        )
    simulated = checks.integer(
        "simulated_cars", simulated_cars, 1, cars, f"an integer from 1 to cars = {cars}"
    )
    check_cars(simulated, model)
    vehicle_model(model, veh, simulated)  # the vehicle has what the model needs
    if name is None:
        name = f"{veh.name} {speed:g} km/h {per_day:g}/day"
    if not isinstance(name, str) or not name.strip():
        checks.refuse("name", name, "a non-empty string")
    return Traffic(
        name, veh, model, cars, speed, per_day, profile, int(seed), contact, psd, simulated, profile_std
    )


# --- arguments ----------------------------------------------------------------------------------
def _line(line) -> Line:
    from ..lines import as_line

    if not isinstance(line, (Line, Track, str, Path)):
        checks.refuse("line", line, "a Line (railbook.join_tracks, ...), a Track or its name")
    return as_line(line)


def _traffics(value) -> tuple:
    items = (
        [value] if isinstance(value, Traffic) else list(value) if isinstance(value, (list, tuple)) else None
    )
    if not items or not all(isinstance(t, Traffic) for t in items):
        checks.refuse("traffic", value, "a railbook.traffic(...) or a non-empty list of them")
    # each checked again as railbook.traffic checks it (a Traffic changed with
    # dataclasses.replace has not been)
    items = [traffic(**{f.name: getattr(t, f.name) for f in dataclasses.fields(t)}) for t in items]
    names = [t.name for t in items]
    if len(set(names)) != len(names):
        checks.refuse("traffic", names, "traffic types of distinct names (traffic(name=...))")
    if len({t.vehicle.gravity for t in items}) > 1:
        checks.refuse("traffic", names, "traffic types of one gravity g (the track's weight)")
    return tuple(items)


def _law_groups(line: Line, law) -> list:
    """[(law, support indices)], one per distinct law: ``law`` for every support, a dict of
    segment track names to laws, or a sequence of one law per segment."""
    seg = line.segment_of_support
    names = [s.track.name for s in line.segments]
    if isinstance(law, _laws._Law):
        per = [law] * len(names)
    elif isinstance(law, dict):
        missing = sorted(set(names) - set(law))
        if missing:
            checks.refuse(
                "law", f"<dict of {sorted(law)}>", f"a law for every segment's track: {missing} have none"
            )
        # a name neither of a segment nor of a bundled track (a law book may serve several
        # lines) is a misspelling, which would otherwise be ignored without a word
        unknown = sorted(set(law) - set(names) - set(list_tracks()), key=str)
        if unknown:
            checks.refuse(
                "law",
                f"<dict of {sorted(law, key=str)}>",
                f"laws for the line's segment tracks {sorted(set(names))} (or other bundled tracks): "
                f"{unknown} is neither",
            )
        per = [law[n] for n in names]
    elif isinstance(law, (list, tuple)) and len(law) == len(names):
        per = list(law)
    else:
        checks.refuse(
            "law",
            law,
            f"a settlement law (railbook.varandas(), li_selig(), sato(), shenton()), a dict of track "
            f"names to laws, or a list of {len(names)} laws (one per segment)",
        )
    for p in per:
        if not isinstance(p, _laws._Law):
            checks.refuse(
                "law", p, "a settlement law made by railbook.varandas(), li_selig(), sato() or shenton()"
            )
    groups = []
    for p in dict.fromkeys(per):
        idx = np.flatnonzero(np.isin(seg, [i for i, q in enumerate(per) if q == p]))
        groups.append((p, idx))
    return groups


def _key(line, trafs, groups, days, feedback, bound, force_tol, epb, scheme, max_step) -> str:
    payload = {
        "line": as_dict(line),
        "traffic": [t.record() for t in trafs],
        "laws": [[type(p).__name__, dataclasses.asdict(p), idx.tolist()] for p, idx in groups],
        "days": days,
        "feedback": feedback,
        "max_increment": bound,
        "max_force_change": force_tol,
        "elements_per_bay": epb,
        "scheme": scheme,
        "version": __version__,
    }
    if max_step is not None:  # (the keys of runs without it as they were: their caches resume)
        payload["max_step"] = max_step
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=float).encode()).hexdigest()


# --- the cache of finished steps --------------------------------------------------------------
class _Steps:
    """The finished steps of one settlement run: ``<folder>/settle-<key>/step-NNNNN.npz``."""

    def __init__(self, folder, key: str):
        self.folder = None
        if folder is not None:
            root = files.check_folder(folder, "cache", create=True)
            self.folder = root / f"settle-{key[:32]}"
            if self.folder.exists() and not self.folder.is_dir():
                checks.refuse(
                    "cache",
                    str(folder),
                    f"a folder in which {self.folder.name} (this run's steps) is not a file",
                )
            self.folder.mkdir(exist_ok=True)
        self.key = key

    def _path(self, k: int) -> Path:
        return self.folder / f"step-{k:05d}.npz"

    @staticmethod
    def _digest(arrays: dict) -> str:
        h = hashlib.sha256()
        for name in sorted(arrays):
            a = np.ascontiguousarray(arrays[name])
            h.update(name.encode() + str(a.dtype).encode() + repr(a.shape).encode() + a.tobytes())
        return h.hexdigest()

    def load(self) -> list:
        """The finished steps in order, up to the first missing or damaged one."""
        rows = []
        while self.folder is not None and self._path(len(rows)).exists():
            path = self._path(len(rows))
            try:
                with np.load(path, allow_pickle=False) as z:
                    arrays = {k: z[k] for k in z.files}
                ok = str(arrays.pop("key")) == self.key and str(arrays.pop("checksum")) == self._digest(
                    arrays
                )
                # a step file copied or moved into another's place: the days must grow from 0
                day = float(arrays["day"])
                ok = ok and (day > float(rows[-1]["day"]) if rows else day == 0.0)
            except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error):
                ok = False
            if not ok:
                warnings.warn(
                    f"cache file {path} is corrupted; the run continues from the step before it",
                    RuntimeWarning,
                    stacklevel=3,
                )
                break
            rows.append(arrays)
        return rows

    def save(self, k: int, row: dict) -> None:
        if self.folder is None:
            return
        arrays = {name: np.asarray(v) for name, v in row.items()}
        buf = io.BytesIO()
        np.savez_compressed(buf, key=np.array(self.key), checksum=np.array(self._digest(arrays)), **arrays)
        try:
            files.write_atomic(self._path(k), buf.getvalue())
        except OSError as exc:
            warnings.warn(
                f"cache file {self._path(k)} cannot be written ({exc.strerror}); the run goes on, "
                "but a rerun computes this step again",
                RuntimeWarning,
                stacklevel=3,
            )


def _pack(row: dict, groups) -> dict:
    out = {k: v for k, v in row.items() if k != "states"}
    for g, state in enumerate(row["states"]):
        for name, a in state.items():
            out[f"state{g}_{name}"] = a
    return out


def _unpack(arrays: dict, groups) -> dict:
    row = {k: v for k, v in arrays.items() if not k.startswith("state")}
    row["day"] = float(row["day"])
    row["states"] = [
        {name: arrays[f"state{g}_{name}"] for name in p._state_keys} for g, (p, _) in enumerate(groups)
    ]
    return row


# --- progress -------------------------------------------------------------------------------------
class _Progress:
    def __init__(self, show, days):
        self.callback = show if callable(show) else None
        self.enabled = bool(show) and self.callback is None
        self.days, self.t0 = days, time.perf_counter()

    def __call__(self, day, step, cached):
        if self.callback is not None:
            self.callback(day, self.days, step)
            return
        if not self.enabled:
            return
        try:
            sys.stderr.write(
                f"\rsettle: day {day:9.2f} of {self.days:g}, step {step} ({cached} from cache), "
                f"{time.perf_counter() - self.t0:5.0f} s"
            )
            if day >= self.days:
                sys.stderr.write("\n")
            sys.stderr.flush()
        except (OSError, ValueError):  # stderr closed: the work goes on
            self.enabled = False


# --- the loop ---------------------------------------------------------------------------------------
def settle(
    line,
    traffic,
    law,
    days,
    feedback=True,
    max_increment=MAX_INCREMENT,
    max_force_change=MAX_FORCE_CHANGE,
    max_steps=2000,
    elements_per_bay=None,
    cache=None,
    progress=None,
    scheme="implicit",
    max_step=None,
):
    """The settlement of a line's supports under traffic, with the track it makes (module docstring).

    Every argument is checked, and every traffic type's passage built, before anything is
    computed.

    Parameters
    ----------
    line : Line, Track or str  (a Track: one segment of its own length)
    traffic : Traffic or list of Traffic  (railbook.traffic)
    law : settlement law, dict or list  one law for every support (railbook.varandas(),
        li_selig(), sato(), shenton()); a dict of segment track names to laws; or one per segment
    days : float  [day]  > 0
    feedback : bool  the closed loop (True) or the forces of the initial line throughout (False)
    max_increment : float  [m]  > 0, the largest settlement increment of a step over the sleepers
    max_force_change : float or None  [-]  > 0, the largest departure of the peak support
        forces after a step (where every wheel passes) from those the step predicted (explicit:
        its start's), relative to the force predicted (or the mean peak, where larger); a step
        that departs more is retried shorter, unless halving it no longer helps (a void opening
        under a bonded sleeper: a jump any step makes). None (or ``feedback=False``): only
        ``max_increment`` bounds the step
    max_steps : int  most steps (a run that would need more is stopped with a RuntimeError)
    elements_per_bay : int, optional  of the dynamics and the rest state (default ELEMENTS_PER_BAY)
    cache : str or Path, optional  folder keeping every finished step (resume)
    progress : bool, callable or None  a line on stderr (None: when stderr is a terminal), or a
        callback(day, days, step)
    scheme : {"implicit", "explicit"}  the step (railbook.design.settle_step): the law sees the
        forces of the step's end as the track's statics predicts them (linearly implicit: the
        load that a settling sleeper sheds onto its neighbours is stable for any step) or the
        forces of its start (explicit, as Nielsen & Li 2018); the one-way method is explicit
    max_step : float or None  [day]  > 0, the longest step: the track is updated at least this
        often (``max_step=0.02`` with ``max_force_change=None``: steps of two trains of 100 a
        day wherever one settles less than ``max_increment``, as a study in fixed steps makes
        them; a step that the force control rejects is tried again shorter, as with the bound);
        at least ``days / max_steps`` (fewer steps could not reach the days); None: no limit.
        Next to a change of support, once the impacts on hanging sleepers start, fixed steps of
        at most 2 trains converge where the default controls do not (docs/model.md, Settlement)

    Returns
    -------
    xarray.Dataset over (day, sleeper): ``settlement`` [m], ``gap`` [m], ``rail_level`` [m]
    (positive down), ``static_support_force`` [N]; over (day, traffic, sleeper):
    ``peak_support_force`` [N] (what the law sees); over (day, traffic): ``cycles`` (axle
    passes so far); coordinates ``day`` [day] (the end of every step, 0 first),
    ``x_sleeper`` [m], ``traffic``; attrs: the law(s), the traffic, the settings, what is flagged
    """
    from ..track import check_elements_per_bay

    base = _line(line)
    trafs = _traffics(traffic)
    groups = _law_groups(base, law)
    days = checks.number("days", days, "day", "a finite number > 0", lo=0.0, lo_open=True)
    feedback = checks.boolean("feedback", feedback)
    bound = checks.number("max_increment", max_increment, "m", "a finite number > 0", lo=0.0, lo_open=True)
    force_tol = (
        math.inf
        if max_force_change is None
        else checks.number(
            "max_force_change", max_force_change, "", "None or a finite number > 0", lo=0.0, lo_open=True
        )
    )
    if not feedback:  # the one-way method's forces never change: only the bound steps
        force_tol = math.inf
    max_steps = checks.integer("max_steps", max_steps, 1, 10**6)
    epb = ELEMENTS_PER_BAY if elements_per_bay is None else check_elements_per_bay(elements_per_bay)
    if progress is not None and not callable(progress) and not isinstance(progress, (bool, np.bool_)):
        checks.refuse("progress", progress, "True, False, None or a callable(day, days, step)")
    if callable(progress):
        try:
            inspect.signature(progress).bind(0.0, 1.0, 0)
        except TypeError:
            checks.refuse("progress", progress, "a callable taking (day, days, step)")
        except ValueError:  # a callable without a signature (a builtin): called as it is
            pass
    scheme = checks.choice("scheme", scheme, SCHEMES)
    if max_step is not None:
        max_step = checks.number(
            "max_step", max_step, "day", "None or a finite number > 0", lo=0.0, lo_open=True
        )
        if days / max_step > max_steps:  # more steps than allowed, for certain: refused now
            checks.refuse(
                "max_step",
                max_step,
                f"at least days / max_steps = {days / max_steps:g} day (days = {days:g} in at most "
                f"max_steps = {max_steps} steps)",
            )
    if not feedback:  # the one-way method's forces never change: nothing to predict
        scheme = "explicit"
    key = _key(base, trafs, groups, days, feedback, bound, force_tol, epb, scheme, max_step)
    store = _Steps(cache, key)  # the cache checked before the passages are built
    dyn = _Dynamics(base, trafs, epb)  # every passage built and checked
    track = dyn.track
    per_day = np.array([t.cycles_per_day for t in trafs])
    names = [t.name for t in trafs]  # a law's refusal names the traffic type
    n = base.n_supports

    def dynamics(rest, voided, day):
        return rows[0]["dynamic"] if (rows and not feedback) else dyn.peaks(rest, voided, day)

    def row(day, s, states, cycles, rest, before=None):
        voided = track.voided(rest, before)
        dyn = dynamics(rest, voided, day)
        static = rows[0]["static"] if (rows and not feedback) else rest["force"]
        return {
            "day": np.float64(day),
            "settlement": s,
            "states": states,
            "cycles": cycles,
            "dynamic": dyn,
            "static": rest["force"],
            "peak": np.maximum(dyn + static[None, :], 0.0),
            "gap": rest["gap"],
            "rail": rest["rail"] - track.reference["rail"],
            "closed": rest["closed"],
            "voided": voided,
            "clipped": np.int64(clipped(rest["gap"])),
            "bound": np.float64(bound),
            "rejected": np.int64(0),
        }

    rows = [_unpack(a, groups) for a in store.load()]
    cached = len(rows)
    show = _Progress(sys.stderr.isatty() if progress is None else progress, days)
    if not rows:
        zero = np.zeros(n)
        rows.append(
            row(
                0.0,
                zero,
                [p.initial_state(len(idx)) for p, idx in groups],
                np.zeros(len(trafs)),
                track.rest(zero),
            )
        )
        store.save(0, _pack(rows[0], groups))
    show(rows[-1]["day"], len(rows) - 1, cached)
    checked = dyn.interior()  # the force changes that shrink a step: where every wheel passes
    J = Sensitivity(track.force_sensitivity()) if scheme == "implicit" else None
    while rows[-1]["day"] < days:
        if len(rows) > max_steps:
            raise RuntimeError(
                f"max_steps = {max_steps} steps reached at day {rows[-1]['day']:g} of {days:g}; raise "
                "max_steps or max_increment (the finished steps are kept in the cache)"
            )
        last = rows[-1]
        guess = last["day"] - rows[-2]["day"] if len(rows) > 1 else None
        b, rejected, before = float(last["bound"]), 0, math.inf
        # the longest days of this step: max_step, shrunk with the bound on a rejection (a step
        # that max_step holds shorter than the bound does would else be tried again as it was);
        # the days left are taken whole within a rounding of it (no sliver of a step after)
        cap, left = (math.inf if max_step is None else max_step), days - last["day"]
        while True:
            span = left if left <= cap * (1.0 + 1e-9) else cap
            dt, ds, states, predicted = step(groups, last, per_day, span, b, n, guess, J, names)
            day = days if dt >= left else last["day"] + dt
            s = last["settlement"] + ds
            rest = track.rest(s, last["closed"])
            new = row(day, s, states, last["cycles"] + per_day * dt, rest, last["voided"])
            change = force_change(predicted, new["peak"], checked)
            # the change grows about in proportion to the step: the next bound aims at
            # SAFETY x force_tol, growing at most 2 times, shrinking at least 2 times on a rejection
            aim = SAFETY * force_tol / change if change > 0 else math.inf
            # a change that a smaller step does not make smaller is a jump (a void opens under
            # a sleeper that was bonded: railbook's supports pull until their gap opens), which
            # any step makes: taken
            floor = b <= bound * MIN_BOUND or (max_step is not None and cap <= max_step * MIN_BOUND)
            if change <= force_tol or floor or change > JUMP * before:
                break
            shrink = min(0.5, max(aim, 0.2))
            b, rejected, before = max(b * shrink, bound * MIN_BOUND), rejected + 1, change
            if max_step is not None:
                cap = max(min(cap, dt) * shrink, max_step * MIN_BOUND)
            guess = None
        # a jump taken is no reason for shorter steps after it (it is not the step's doing: a
        # void that opens, or opens and closes again, from one rest state to the next): the
        # next step starts from the bound this one started from. A change above the control
        # taken at the floor (not a jump: it fell with the step) lets the bound grow 2 times;
        # the bound never falls below its floor, so that the days always move on
        if change > force_tol and change > JUMP * before:
            new["bound"] = np.float64(float(last["bound"]))
        else:
            grow = 2.0 if change > force_tol else min(2.0, aim)
            new["bound"] = np.float64(min(bound, max(b * grow, bound * MIN_BOUND)))
        new["rejected"] = np.int64(rejected)
        rows.append(new)
        store.save(len(rows) - 1, _pack(rows[-1], groups))
        show(day, len(rows) - 1, cached)
    return _dataset(rows, base, trafs, groups, feedback, bound, force_tol, epb, track, scheme, max_step)


class _Dynamics:
    """The passages of every traffic type over a line as it is at rest (its voids, its rail's
    settled profile): the peak dynamic support force of each at every sleeper."""

    def __init__(self, line, trafs, epb):
        from ..case import make_case
        from ..options import BY_NAME

        self.line, self.trafs, self.epb = line, trafs, epb
        self.extra = {"run_in": 0.0} if "run_in" in BY_NAME else {}  # every sleeper's envelope kept
        self.randoms = [random_profile(line, t.profile, t.seed, t.psd, t.profile_std) for t in trafs]
        self.spans = [
            make_case(track=line, profile=r, elements_per_bay=epb, **t.options(), **self.extra)
            .vehicle_model()
            .span
            for t, r in zip(trafs, self.randoms)
        ]
        self.track = SettledTrack(line, epb, trafs[0].vehicle.gravity)
        ref = self.track.reference["u"]
        self.ref_rail = [self.track.rail_at(ref, r["x"].values) for r in self.randoms]

    def interior(self) -> np.ndarray:
        """The sleepers every wheel of every traffic type's simulated train passes at speed: from
        FREE_RAIL + span + RAMP_LENGTH after the line's start (the train starts at rest, its
        profile ramped in) to FREE_RAIL + span before its end (where its wheels stop); all of
        them if none is."""
        from ..base.defaults import FREE_RAIL, RAMP_LENGTH

        x, span = self.line.x_sleepers, max(self.spans)
        inside = (x > FREE_RAIL + span + RAMP_LENGTH) & (x < self.line.length - FREE_RAIL - span)
        return inside if inside.any() else np.ones(len(x), bool)

    def peaks(self, rest, voided=None, day=0.0) -> np.ndarray:
        """(n_traffic, n_supports) [N] the envelope of the simulated car's support forces, the
        supports ``voided`` unilateral (SettledTrack.voided; default: those that hang) (on
        ``day`` [day], for the messages)."""
        from ..passage import simulate

        now, _ = self.track.line_with(rest["gap"], voided)
        out = np.zeros((len(self.trafs), self.line.n_supports))
        for i, (t, r) in enumerate(zip(self.trafs, self.randoms)):
            change = self.track.rail_at(rest["u"], r["x"].values) - self.ref_rail[i]
            prof = fed_profile(r, change, self.spans[i])
            size = np.abs(prof.values)
            j = int(np.argmax(size))
            worst = float(size[j])
            if worst > MAX_PROFILE_AMPLITUDE:
                raise RuntimeError(
                    f"on day {day:g}, the settled rail of traffic {t.name!r} lies {worst * 1e3:.1f} mm "
                    f"from its level at x = {float(prof['x'][j]):g} m, beyond the "
                    f"{MAX_PROFILE_AMPLITUDE * 1e3:g} mm a passage takes (a track far beyond any "
                    "maintenance limit; railbook models no tamping): settle fewer days (the "
                    "finished steps are kept in the cache)"
                )
            ds = simulate(track=now, profile=prof, elements_per_bay=self.epb, **t.options(), **self.extra)
            f = ds["max_support_force_along_track"].values
            if f.shape != (self.line.n_supports,) or not np.allclose(
                ds["x_sleeper"].values, self.line.x_sleepers
            ):
                raise RuntimeError("the passage's sleepers are not the line's")  # pragma: no cover
            if not np.all(np.isfinite(f)):
                j = int(np.flatnonzero(~np.isfinite(f))[0])
                raise RuntimeError(
                    f"the support forces of traffic {t.name!r} at x = {self.line.x_sleepers[j]:g} m are "
                    f"{f[j]!r} (the passage diverged): no settlement can follow from them"
                )
            out[i] = f
        return out


def peak_support_forces(line, traffic, elements_per_bay=None):
    """The forces a settlement law sees on a line before any settlement (the one-way method's).

    Parameters
    ----------
    line : Line, Track or str
    traffic : Traffic or list of Traffic
    elements_per_bay : int, optional

    Returns
    -------
    xarray.DataArray (traffic, sleeper) [N]: the envelope of the simulated car's support forces
    plus each support's static share of the track's weight (as :func:`settle` feeds its law;
    :func:`railbook.accumulate` takes it)
    """
    import xarray as xr

    from ..track import check_elements_per_bay

    base = _line(line)
    trafs = _traffics(traffic)
    epb = ELEMENTS_PER_BAY if elements_per_bay is None else check_elements_per_bay(elements_per_bay)
    dyn = _Dynamics(base, trafs, epb)
    rest = dyn.track.reference
    f = np.maximum(dyn.peaks(rest) + rest["force"][None, :], 0.0)
    return xr.DataArray(
        f,
        dims=("traffic", "sleeper"),
        coords={
            "traffic": ("traffic", np.array([t.name for t in trafs], dtype=object)),
            "sleeper": ("sleeper", np.arange(base.n_supports)),
            "x_sleeper": ("sleeper", base.x_sleepers, {"units": "m", "long_name": "position along the line"}),
        },
        attrs={"units": "N", "long_name": "peak support force of one axle passage, with the track's weight"},
    )


def _dataset(rows, line, trafs, groups, feedback, bound, force_tol, epb, track, scheme, max_step):
    import xarray as xr

    day = np.array([r["day"] for r in rows])

    def stack(k):
        return np.stack([np.asarray(r[k]) for r in rows])

    dims, dims3 = ("day", "sleeper"), ("day", "traffic", "sleeper")
    ds = xr.Dataset(
        {
            "settlement": (
                dims,
                stack("settlement"),
                {"units": "m", "long_name": "settlement of the support"},
            ),
            "gap": (dims, stack("gap"), {"units": "m", "long_name": "void under the sleeper at rest"}),
            "rail_level": (
                dims,
                stack("rail"),
                {
                    "units": "m",
                    "long_name": "change of the rail's vertical level at the sleeper (positive down)",
                },
            ),
            "static_support_force": (
                dims,
                stack("static"),
                {"units": "N", "long_name": "support's static share of the track's weight"},
            ),
            "peak_support_force": (
                dims3,
                stack("peak"),
                {
                    "units": "N",
                    "long_name": "peak support force of one axle passage, with the track's weight",
                },
            ),
            "cycles": (
                ("day", "traffic"),
                stack("cycles"),
                {"units": "1", "long_name": "axle passes so far"},
            ),
        },
        coords={
            "day": ("day", day, {"units": "day", "long_name": "time"}),
            "sleeper": (
                "sleeper",
                np.arange(line.n_supports),
                {"long_name": "support index from the line's start"},
            ),
            "x_sleeper": ("sleeper", line.x_sleepers, {"units": "m", "long_name": "position along the line"}),
            "traffic": ("traffic", np.array([t.name for t in trafs], dtype=object)),
        },
    )
    laws = {
        f"{type(p).__name__} on "
        + ", ".join(sorted({line.segments[i].track.name for i in line.segment_of_support[idx]})): repr(p)
        for p, idx in groups
    }
    ds.attrs = {
        "line": line.name,
        "law": json.dumps(laws),
        "law_sources": json.dumps({type(p).__name__: p.source for p, _ in groups}),
        "traffic": json.dumps([t.record() | {"vehicle": t.vehicle.name} for t in trafs]),
        "method": "closed loop (Nielsen & Li 2018)" if feedback else "one-way (forces of the initial line)",
        "feedback": int(feedback),
        "max_increment": bound,
        "max_force_change": force_tol if math.isfinite(force_tol) else "none",
        "max_step": "none" if max_step is None else max_step,
        "steps": len(rows) - 1,
        "rejected_steps": int(sum(int(r["rejected"]) for r in rows)),
        "elements_per_bay": epb,
        "scheme": scheme,
        "gravity": track.gravity,
        "track_mass": track.mass,
        "gaps_clipped": int(max(int(r["clipped"]) for r in rows)),
        "flagged": FLAGGED,
        "railbook": __version__,
    }
    return ds


def step_convergence(results) -> list:
    """[(max_increment [m], largest difference of the final settlement from the finest [m])] of
    runs that differ only in max_increment (finest last is not needed: sorted here)."""
    runs = sorted(results, key=lambda d: -float(d.attrs["max_increment"]))
    finest = runs[-1]["settlement"].isel(day=-1).values
    return [
        (float(d.attrs["max_increment"]), float(np.max(np.abs(d["settlement"].isel(day=-1).values - finest))))
        for d in runs[:-1]
    ]
