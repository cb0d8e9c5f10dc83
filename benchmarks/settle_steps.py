"""The closed loop's steps against its accuracy (docs/model.md, "Settlement", the loop):
a 70 m ballast -> Rheda 2000 line under 60 trains a day (hs17t, full car, 300 km/h, smooth
rail), 30 days; the largest final settlement next to the slab and the steps of the default
step (linearly implicit, 10 % force control, 0.5 mm bound; and 1 mm), of tighter and looser
force controls, and of the explicit step with the 5 % control it needs (1 mm bound); with
--reference, the bound alone from 1 mm down to 0.0625 mm for both schemes (the implicit one
at 0.0625 mm is the converged reference). Prints one line per run; takes about a minute
(three with --reference).

With --junction, the line and traffic of benchmarks/settle.py instead (a 200 m ballast ->
Rheda 2000 line, 100 trains a day on D1), 100 days, under force controls of 10, 5 and 2.5 %
and a 0.25 mm bound: how far the settlement next to the junction, where sleepers hang, is
converged by the controls (docs/model.md, "Settlement"). Some 15 minutes on one core; --part
1 or 2 runs half of them (two processes, one per core); --law shenton the same with a law
that has no memory of the load sequence (SHENTON_STUDY; some 3 minutes).

With --onset, that line and traffic over 34 days in fixed steps of 4, 2 and 1 trains
(``max_step``), under the defaults, and in steps of 4 trains with Varandas's gamma 0.1 %
larger and smaller: where the settlement next to the junction converges (before the impacts
on its hanging sleepers start) and how the day they start moves (docs/model.md,
"Settlement"). Some 68 minutes on one core; --part 1 (the steps of 1 train and the defaults)
and 2 (the rest) split it into two processes of some 31 and 37 minutes.

With --after-onset, that line and traffic in fixed steps of 4 trains to day 24 (before the
onset), then from that one state to day 34 under the defaults, tighter controls, the bound
alone and in fixed steps of 4, 2, 1, 0.5 and 0.25 trains: whether the settlement after the
onset converges as the steps shrink, and under the controls (docs/model.md, "Settlement").
Some 2 hours on one core; --part 1 (a quarter train) and 2 (the rest), each with its own
first 24 days (6 minutes), in two processes of some 55 and 65 minutes.

Run: python benchmarks/settle_steps.py [--reference] [--junction [--part {1,2}] [--law L]]
     python benchmarks/settle_steps.py --onset [--part {1,2}]
     python benchmarks/settle_steps.py --after-onset [--part {1,2}]
"""

import argparse
import time

import numpy as np

import railbook as rb


def run(line, law, traffic, days=30.0, **kw):
    t0 = time.perf_counter()
    ds = rb.settle(line, traffic, law, days, progress=False, **kw)
    s = ds["settlement"].isel(day=-1)
    shown = {k: v for k, v in kw.items() if k != "cache"}  # (a study's temporary folder)
    print(
        f"{shown}: largest settlement {float(s.max()) * 1e3:.3f} mm, {ds.attrs['steps']} steps "
        f"({ds.attrs['rejected_steps']} rejected), {time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    return ds


#: --law shenton: Shenton's form (a count law: no memory of the load sequence) at Varandas's
#: force exponent (alpha + 1 = 1.6), K1 and K2 chosen here so that the open ballast settles
#: about as much in 100 days (7.1 against 7.5 mm): a study of what the load memory does, not a
#: parameter set of the literature
SHENTON_STUDY = {"K1": 4.2e-4, "K2": 7e-9, "load_exponent": 1.6}


def laws(ballast=None):
    """The laws of both modes: ``ballast`` (default Varandas et al.) on the ballast, Li & Selig
    under the slab."""
    return {
        "ballast": rb.varandas() if ballast is None else ballast,
        "rheda2000": rb.li_selig(support_width=0.65, support_length=1.4, depth=0.8),
    }


def junction_line():
    """(line, traffic, the sleepers of the 3 m of ballast next to the junction) of
    benchmarks/settle.py: 200 m ballast -> Rheda 2000, 100 trains a day on D1."""
    line = rb.join_tracks([("ballast", 100.0), ("rheda2000", 100.0)])
    x = line.x_sleepers
    return line, rb.traffic(per_day=100), (x > 97.0) & (x < 100.0)


def junction(part=None, law_name="varandas"):
    """The 100 days of benchmarks/settle.py's line and traffic under several step controls: the
    largest settlement, the mean over the 3 m of ballast next to the junction, the largest
    beyond them (the ballast 30 m from the line's start on: what every wheel passes at speed),
    the mean and largest of the open ballast (30-90 m), the mean of the slab (110-170 m) and
    the mean over the line [mm]."""
    line, traffic, near = junction_line()
    law = laws(None if law_name == "varandas" else rb.shenton(**SHENTON_STUDY))
    x = line.x_sleepers
    beyond = (x > 30.0) & (x <= 97.0)
    open_ballast = (x > 30.0) & (x < 90.0)
    slab = (x > 110.0) & (x < 170.0)
    controls = [
        {},
        {"max_force_change": 0.05},
        {"max_increment": 0.25e-3},
        {"max_force_change": 0.025},
    ]
    if part is not None:
        controls = controls[part - 1 :: 2]
    for kw in controls:
        ds = run(line, law, traffic, 100.0, **kw)
        s = ds["settlement"].isel(day=-1).values * 1e3
        print(
            f"  {kw or 'the defaults'}: largest {s.max():.2f} mm at x = {x[s.argmax()]:g} m; next to the "
            f"junction (97-100 m) mean {s[near].mean():.2f} mm; largest beyond {s[beyond].max():.2f} mm; "
            f"open ballast (30-90 m) mean {s[open_ballast].mean():.3f}, "
            f"largest {s[open_ballast].max():.3f} mm; "
            f"slab (110-170 m) mean {s[slab].mean():.3f} mm; mean {s.mean():.3f} mm; "
            f"{ds.attrs['steps'] + ds.attrs['rejected_steps'] + 1} passages",
            flush=True,
        )


#: --onset: the days at which the runs are compared, and the onset's measure: the first day
#: from ONSET_FROM on which the largest settlement has grown by more than ONSET_RISE [m]
#: within ONSET_DAYS (the fresh ballast's first days settle faster: 2.4 mm in 0.36 days)
ONSET_AT, ONSET_FROM, ONSET_RISE, ONSET_DAYS = (20.0, 24.5, 25.5, 30.0, 34.0), 10.0, 0.5e-3, 0.5


def onset(ds) -> float:
    """[day] the first day from ONSET_FROM on which the largest settlement grew by ONSET_RISE
    within ONSET_DAYS (nan: never)."""
    day = ds["day"].values
    top = ds["settlement"].max("sleeper").values
    rise = top - np.interp(day - ONSET_DAYS, day, top)
    fast = np.flatnonzero((day >= ONSET_FROM) & (rise > ONSET_RISE))
    if len(fast):
        return float(day[fast[0]])
    return float("nan")


def onsets(part=None, days=34.0):
    """The 200 m line of --junction, 34 days, in fixed steps of 4, 2 and 1 trains
    (``max_step``, no force control; the first trains on the fresh track settle more than the
    bound and take shorter steps), under the default controls, and in steps of 4 trains with
    Varandas's gamma 0.1 % larger and smaller: the largest settlement and the mean next to
    the junction (97-100 m) at the days ONSET_AT, and the day the impacts on the hanging
    sleepers start settling them fast (:func:`onset`)."""
    line, traffic, near = junction_line()
    fixed = {"max_force_change": None, "max_steps": 10000}  # (one train: 3400 steps)
    runs = [
        ("4 trains", laws(), {**fixed, "max_step": 0.04}),
        ("2 trains", laws(), {**fixed, "max_step": 0.02}),
        ("1 train", laws(), {**fixed, "max_step": 0.01}),
        ("the defaults", laws(), {}),
        ("4 trains, gamma +0.1 %", laws(rb.varandas(gamma=0.01001)), {**fixed, "max_step": 0.04}),
        ("4 trains, gamma -0.1 %", laws(rb.varandas(gamma=0.00999)), {**fixed, "max_step": 0.04}),
    ]
    if part is not None:  # the two halves of about equal work
        runs = [runs[i] for i in ((2, 3) if part == 1 else (0, 1, 4, 5))]
    for name, law, kw in runs:
        _report(name, run(line, law, traffic, days, **kw), near)


#: --after-onset: the first AFTER_FROM days in fixed steps of AFTER_FIRST days (4 trains: converged
#: to 0.015 mm there, before the onset), then to day 34 in these steps [day] (10 days: 1000 trains)
AFTER_FROM, AFTER_FIRST = 24.0, 0.04
AFTER_STEPS = {"4 trains": 0.04, "2 trains": 0.02, "1 train": 0.01, "0.5 train": 0.005, "0.25 train": 0.0025}


class _Stop(Exception):
    pass


def _continued(line, law, traffic, days, first, cache, **kw):
    """rb.settle(line, traffic, law, days, **kw) whose steps up to the end of ``first`` (a run's
    cache folder of the same line, traffic and law) are that run's: its step files, signed
    with this run's key (railbook.design.settle keeps a run's steps under a key of all its
    settings; a study driver's use of that private format, not railbook's API). The key is
    read from a first start of the run, stopped at its first report (step 0 saved): settle's
    own normalisation of the arguments, at the cost of building the passages twice."""
    from railbook.design.settle import _Steps

    def stop(day, days_, step):  # settle has saved its step 0 (and its key) by its first report
        raise _Stop

    before = set(cache.glob("settle-*"))
    try:
        rb.settle(line, traffic, law, days, cache=cache, progress=stop, **kw)
    except _Stop:
        pass
    (folder,) = set(cache.glob("settle-*")) - before
    with np.load(folder / "step-00000.npz", allow_pickle=False) as z:
        key = str(z["key"])
    steps = _Steps(cache, key)
    for path in sorted(first.glob("step-*.npz")):
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files if k not in ("key", "checksum")}
        steps.save(int(path.stem.split("-")[1]), arrays)
    return run(line, law, traffic, days, cache=cache, **kw)


def after_onset(part=None, days=34.0):
    """The 200 m line of --junction in fixed steps of 4 trains to day AFTER_FROM (before the
    onset), then from that one state to day 34 under the default controls, tighter ones, the
    bound alone, and in fixed steps of 4 trains down to a quarter of one (AFTER_STEPS: the
    peaks of one passage then stand for 8 of a train's 32 axle passes): whether the
    settlement after the onset converges as the steps shrink, and under the controls. Part 1:
    a quarter train; part 2: the rest; each first runs the 24 days itself (module docstring:
    the times)."""
    import tempfile
    from pathlib import Path

    line, traffic, near = junction_line()
    fixed = {"max_force_change": None, "max_steps": 20000}
    controls = [
        ("the defaults", {}),
        ("5 %", {"max_force_change": 0.05}),
        ("2.5 %", {"max_force_change": 0.025}),
        ("0.1 mm bound, 10 %", {"max_increment": 0.1e-3}),
        ("0.5 mm bound alone", fixed),
    ]
    runs = controls + [(k, {**fixed, "max_step": v}) for k, v in AFTER_STEPS.items()]
    if part is not None:
        runs = runs[-1:] if part == 1 else runs[:-1]
    with tempfile.TemporaryDirectory(prefix="railbook-after-onset-") as tmp:
        cache = Path(tmp)
        run(line, laws(), traffic, AFTER_FROM, cache=cache, **{**fixed, "max_step": AFTER_FIRST})
        (first,) = cache.glob("settle-*")
        for name, kw in runs:
            ds = _continued(line, laws(), traffic, days, first, cache, **kw)
            _report(name, ds, near)


def _report(name, ds, near):
    """One line: the onset and, on the days ONSET_AT, the largest settlement and the mean
    next to the junction."""
    day, s = ds["day"].values, ds["settlement"].values * 1e3
    at = []
    for d in ONSET_AT:
        i = min(int(np.searchsorted(day, d - 1e-9)), len(day) - 1)
        at.append(f"day {day[i]:.2f}: {s[i].max():.3f} ({s[i][near].mean():.3f})")
    print(f"  {name}: onset on day {onset(ds):.2f}; largest (mean 97-100 m) [mm] on", end=" ")
    print(", ".join(at), flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reference", action="store_true", help="the bound-only runs too")
    p.add_argument("--junction", action="store_true", help="the 200 m line's 100 days instead")
    p.add_argument(
        "--part", type=int, choices=(1, 2), help="with --junction, --onset or --after-onset: half of its runs"
    )
    p.add_argument(
        "--law",
        choices=("varandas", "shenton"),
        default="varandas",
        help="with --junction: the ballast's law (shenton: SHENTON_STUDY, no load memory)",
    )
    p.add_argument("--onset", action="store_true", help="the 200 m line's 34 days in fixed steps")
    p.add_argument(
        "--after-onset", action="store_true", help="its days 24-34 in fixed steps down to a quarter train"
    )
    a = p.parse_args(argv)
    if a.onset or a.after_onset:
        if a.onset and a.after_onset:
            p.error("--onset and --after-onset are two studies: one at a time")
        if a.junction or a.law != "varandas":
            p.error("--onset and --after-onset run their own line and Varandas's law: no --junction or --law")
        (onsets if a.onset else after_onset)(a.part)
        return
    if a.junction:
        junction(a.part, a.law)
        return
    line = rb.join_tracks([("ballast", 35.0), ("rheda2000", 35.0)])
    law = laws()
    traffic = rb.traffic(profile="smooth")
    run(line, law, traffic)  # the defaults
    run(line, law, traffic, max_increment=1e-3)
    run(line, law, traffic, max_force_change=0.05)
    run(line, law, traffic, max_force_change=0.2)
    run(line, law, traffic, max_increment=1e-3, max_force_change=0.05, scheme="explicit")
    if a.reference:
        for scheme in ("implicit", "explicit"):
            for b in (1e-3, 0.5e-3, 0.25e-3, 0.125e-3, 0.0625e-3):
                run(line, law, traffic, max_increment=b, max_force_change=None, scheme=scheme)


if __name__ == "__main__":
    main()
