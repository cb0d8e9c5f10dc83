"""The ``railbook`` command line: modes, simulate, sweep, reproduce, explore.

Exit status: 0 on success, 2 on bad input or an operating-system error (one line on stderr,
no traceback; checked before computing where possible: ``--out``, ``--cache``), 1 when a
worker process died or a notebook failed, 130 when interrupted (SIGINT, Ctrl-C), 143 when
terminated (SIGTERM), 141 when stdout's reader went away (a broken pipe); an interrupted or
terminated sweep keeps its finished cases in the cache.
"""

from __future__ import annotations

import argparse
import decimal
import math
import os
import signal
import sys
import threading

from .parameters import ParameterError

#: most speeds ``--speeds`` may ask for (all ranges and values together): a sweep runs one
#: passage per speed, track, profile and seed; more speeds than this is a typing error
#: (a step of 1e-3 km/h where 10 was meant), not a sweep. Give a larger step to stay below.
MAX_SPEEDS = 10_000
#: exit statuses
EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_TERMINATED, EXIT_BROKEN_PIPE = 2, 1, 130, 143, 141


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM, so it unwinds as a Ctrl-C does (caches kept)."""


def _speed_number(text: str, whole: str, what: str) -> decimal.Decimal:
    try:
        d = decimal.Decimal(text.strip())
    except (decimal.InvalidOperation, ValueError):
        raise ValueError(
            f"--speeds {whole!r} is not allowed; {what} {text.strip()!r} is not a number "
            "(give start:stop:step, e.g. 200:360:20, or plain values in km/h)"
        ) from None
    if not d.is_finite() or not math.isfinite(float(d)):
        raise ValueError(f"--speeds {whole!r} is not allowed; {what} must be a finite number of km/h")
    return decimal.Decimal(repr(float(d)))  # the float it stands for, in its shortest decimal form


def parse_speeds(values) -> list[float]:
    """Speeds from "start:stop:step" (stop included when on the grid) and/or plain numbers.

    Decimal arithmetic, so "200:201:0.1" gives 200.0, 200.1, ..., 201.0 exactly as typed.

    Parameters
    ----------
    values : iterable of str  (a single str is one value)  [km/h]

    Returns
    -------
    list of float  [km/h], in the order given

    Raises
    ------
    ValueError  not a number, not finite, step <= 0, stop < start, a speed given twice, or
        more than MAX_SPEEDS speeds (with the count asked for)
    """
    if isinstance(values, str):
        values = [values]
    out: list[float] = []
    for v in values:
        if not isinstance(v, str):
            raise ValueError(
                f"--speeds {v!r} is not allowed; each value must be text (a number or start:stop:step)"
            )
        if ":" in v:
            parts = v.split(":")
            if len(parts) != 3:
                raise ValueError(f"--speeds {v!r} is not allowed; use start:stop:step, e.g. 200:360:20")
            a, b, s = (_speed_number(t, v, w) for t, w in zip(parts, ("start", "stop", "step")))
            if not s > 0:
                raise ValueError(f"--speeds {v!r} is not allowed; the step must be > 0")
            if b < a:
                raise ValueError(f"--speeds {v!r} is not allowed; the stop must be >= the start")
            estimate = (float(b) - float(a)) / float(s) + 1  # floats first: no huge Decimal
            if not math.isfinite(estimate) or estimate + len(out) > MAX_SPEEDS:
                raise ValueError(
                    f"--speeds {v!r} is not allowed; it asks for {estimate:.3g} speeds and at most "
                    f"{MAX_SPEEDS} are allowed in one sweep (give a larger step)"
                )
            with decimal.localcontext() as ctx:
                ctx.prec = 50
                n = int((b - a) / s) + 1
                out += [float(a + i * s) for i in range(n)]
        else:
            out.append(float(_speed_number(v, v, "the value")))
        if len(out) > MAX_SPEEDS:
            raise ValueError(
                f"--speeds is not allowed with {len(out)} speeds; at most {MAX_SPEEDS} are allowed "
                "in one sweep"
            )
    seen = set()
    for x in out:
        if x in seen:
            raise ValueError(f"--speeds: {x:g} km/h is given twice; every speed must be distinct")
        seen.add(x)
    return out


def _modes(args) -> int:
    import pandas as pd

    from .parameter_files import load_vehicle
    from .workbook import paper

    load_vehicle(args.vehicle)  # a bad --vehicle is refused before anything is computed
    pd.set_option("display.width", 200)
    pd.set_option("display.max_colwidth", 90)
    print("Table 2: vehicle eigenfrequencies [Hz], wheel on a rigid rail through k_H")
    t2 = paper.table2(args.vehicle)
    print(t2.to_string(index=False))
    print("\nTable 3: peaks of the rail receptance at the model centre [Hz]")
    print(paper.table3().to_string(index=False))
    print("\nPinned-pinned frequency (analytic Timoshenko, exact for point supports):")
    for name in ("ballast", "rheda2000"):
        print(
            f"  {name}: {paper.pinned_pinned_frequency(name):.0f} Hz "
            "(the paper's 1200 Hz for both spacings cannot hold)"
        )
    kp = paper.pad_stiffness_for("rheda2000", 230.0)
    print(
        f"\nRheda 2000: the paper's 230 Hz needs k_p = {kp / 1e6:.0f} kN/mm; "
        "Table 5's 40 kN/mm gives the rail-on-pad peak near 165 Hz."
    )
    return 0


# --- options of a passage on the command line (railbook.options) ---------------------------
def _wheel_flat(text: str):
    """A wheel flat from ``LENGTH[:KIND[:WHEEL[:POSITION]]]`` (m, new|rounded, 0 = leading, m)."""
    from .defects import wheel_flat

    parts = text.split(":")
    if not 1 <= len(parts) <= 4:
        raise ValueError(
            f"--wheel-flat {text!r} is not allowed; use LENGTH[:KIND[:WHEEL[:POSITION]]], e.g. 0.04:new"
        )
    try:
        length = float(parts[0])
        kind = parts[1] if len(parts) > 1 else "rounded"
        wheel = int(parts[2]) if len(parts) > 2 else 0
        position = float(parts[3]) if len(parts) > 3 else 0.0
    except ValueError:
        raise ValueError(
            f"--wheel-flat {text!r} is not allowed; use LENGTH[:KIND[:WHEEL[:POSITION]]] with numbers for "
            "the length [m], the wheel (0 = leading) and the position [m]"
        ) from None
    return wheel_flat(length=length, kind=kind, wheel=wheel, position=position)


def _bool(text: str) -> bool:
    t = text.strip().lower()
    if t in ("true", "yes", "1", "on"):
        return True
    if t in ("false", "no", "0", "off"):
        return False
    raise argparse.ArgumentTypeError(f"invalid boolean value: {text!r} (true or false)")


def _word_or_metres(name: str, words: tuple):
    """The reader of an option that is one of ``words`` (any case) or a number of metres;
    "none" stands for None (passage_options)."""

    def read(text: str):
        t = text.strip().lower()
        if t in words:
            return t
        try:
            return float(text)
        except ValueError:
            allowed = " or ".join(repr(w) for w in words)
            raise argparse.ArgumentTypeError(
                f"{name} = {text!r} is not allowed; it must be {allowed} or a number [m]"
            ) from None

    read.__name__ = name  # argparse's messages name the reader
    return read


#: how the command line reads each option's value: (type, choices, metavar); options that
#: take several values (vehicle: one per car; wheel_defects: several flats) are marked in
#: _MANY. tests/test_cli.py fails if a passage option has no entry here.
CLI_TYPES = {
    "track": (str, None, "NAME|PATH"),
    "model": (str, ("half_axle", "quarter_bogie", "eighth_vehicle", "bogie", "car"), None),
    "speed": (float, None, "KM/H"),
    "profile": (str, None, "D1|D2|smooth"),
    "seed": (int, None, None),
    "contact": (str, ("linear", "hertz"), None),
    "vehicle": (str, None, "NAME|PATH"),
    "cars": (int, None, None),
    "wheel_defects": (str, None, "LENGTH[:KIND[:WHEEL[:POSITION]]]"),
    "dt": (float, None, "S"),
    "elements_per_bay": (int, None, None),
    "psd": (str, None, None),
    "x_start": (float, None, "M"),
    "x_end": (float, None, "M"),
    "track_length": (float, None, "M"),
    "element_correction": (_bool, None, "true|false"),
    "steps_per_period": (int, None, None),
    "contact_input": (str, ("auto", "trajectory", "profile"), None),
    "run_in": (_word_or_metres("run_in", ("auto",)), None, "auto|M"),
    "window": (_word_or_metres("window", ("auto", "none")), None, "auto|none|M"),
}
#: options whose single value is several words on the command line
_MANY = {"vehicle", "wheel_defects"}


def add_options(parser, sweep: bool = False) -> None:
    """Add a flag for every passage option (railbook.options.OPTIONS) to ``parser``.

    For ``railbook sweep`` (``sweep=True``), track, profile, speed and seed are the plural
    dimensions (--tracks, --profiles, --speeds, --seeds) and every other option takes one or
    more values: several values add a dimension, as in :func:`railbook.sweep`.
    """
    from . import options

    for o in options.OPTIONS:
        if o.flag is None:
            continue
        typ, choices, metavar = CLI_TYPES[o.name]
        help_text = o.doc.replace("%", "%%")
        if sweep and o.name in options.PLURAL:
            plural = options.PLURAL[o.name]
            kw = {"nargs": "+", "metavar": metavar, "help": f"{help_text} (a dimension)"}
            if o.name == "speed":
                parser.add_argument(
                    "--speeds", nargs="+", default=["200:360:20"], help="start:stop:step or values [km/h]"
                )
                continue
            default = {
                "tracks": ["ballast", "rheda2000", "aftrav"],
                "profiles": ["D1", "D2"],
                "seeds": [1, 2, 3],
            }[plural]
            parser.add_argument(f"--{plural}", type=typ, default=default, **kw)
            continue
        kw = {"type": typ, "choices": choices, "metavar": metavar, "dest": o.name}
        if o.name == "wheel_defects":
            parser.add_argument(
                o.flag,
                action="append",
                default=None,
                help="a wheel flat, LENGTH [m][:KIND[:WHEEL[:POSITION [m]]]]; repeat for several",
                **{k: v for k, v in kw.items() if k != "type"},
            )
            continue
        if sweep or o.name in _MANY:
            kw["nargs"] = "+"
        default = None if (sweep or o.name in _MANY) else o.default
        shown = "" if o.default is None or isinstance(o.default, tuple) else f" (default {o.default!r})"
        parser.add_argument(o.flag, default=default, help=help_text + shown, **kw)


def passage_options(args, sweep: bool = False) -> dict:
    """The options given on the command line, as simulate and sweep take them (those not
    given are left to their defaults)."""
    from . import options

    out = {}
    for o in options.OPTIONS:
        if sweep and o.name in options.PLURAL:
            continue
        value = getattr(args, o.name, None)
        if value is None:
            continue
        if o.name == "wheel_defects":  # one value: the list of flats
            value = [_wheel_flat(t) for t in value]
        elif isinstance(value, list) and len(value) == 1:  # several words: a list (a dimension
            value = value[0]  # of a sweep; simulate's vehicles: one per car)
        if o.name == "window":  # "none": the whole route
            value = [None if v == "none" else v for v in value] if isinstance(value, list) else value
            value = None if value == "none" else value
        out[o.name] = value
    return out


# --- the size of what is written, estimated before computing (a full disk fails first) ------
#: bytes of a netCDF file besides its arrays: header, names, attributes (measured: 6-12 kB)
_FILE_OVERHEAD = 16e3
#: bytes of a cache file (JSON) per number it holds, and besides them (measured: 14-24, 1 kB)
_JSON_PER_NUMBER, _JSON_OVERHEAD = 16.0, 2e3


def _sleepers(case) -> int:
    """Supports a passage reports (the ``sleeper`` dim of its envelopes): those of the part
    of the model it reports (``report_length``; a run-in's extension is not reported)."""
    trk = case.track
    length = min(trk.length, getattr(case, "report_length", None) or trk.length)
    n = getattr(trk, "n_supports", None)
    if n is not None:  # a line: its supports, in proportion
        return int(n * length / trk.length) + 1
    return int(length / trk.sleeper_spacing) + 1


def passage_bytes(case) -> float:
    """About the size of the netCDF file of one passage [bytes] (railbook.results): per time
    step five series per wheel (contact and primary force, wheel displacement and position,
    irregularity), one per monitored pad, the time and the rail deflection; five values per
    sleeper (envelopes and static forces)."""
    from .base.defaults import N_PADS

    n_wheels = case.vehicle_model().n_wheels
    return 8.0 * (case.n_steps + 1) * (5 * n_wheels + N_PADS + 2) + 40.0 * _sleepers(case) + _FILE_OVERHEAD


def _case_numbers(case) -> int:
    """Numbers a sweep keeps of one case: a dozen scalars, two per wheel, three per sleeper."""
    return 12 + 2 * case.vehicle_model().n_wheels + 3 * _sleepers(case)


def sweep_bytes(tracks, profiles, speeds, seeds, options, parameters=None) -> tuple[int, float, float]:
    """The cases of a sweep, about the size of its netCDF file and of one cache file [bytes].

    Every option given several values (and every ``--set`` field) multiplies the cases; a
    case is estimated from the first value of each, on every track. Inputs the sweep will
    refuse give sizes 0: the sweep's own message says what is wrong.

    Returns
    -------
    (int, float, float)
        cases, netCDF file [bytes], cache file of one case [bytes]
    """
    from .case import make_case

    n = len(tracks) * len(profiles) * len(speeds) * len(seeds)
    first = {}
    for k, v in options.items():
        if isinstance(v, list):
            n *= len(v)
            v = v[0]
        first[k] = v
    for values in (parameters or {}).values():
        n *= max(1, len(values))
    try:
        numbers = max(
            _case_numbers(make_case(track=t, profile=profiles[0], speed=speeds[0], seed=seeds[0], **first))
            for t in tracks
        )
    except (ValueError, TypeError, LookupError, ParameterError):
        return n, 0.0, 0.0
    return n, 8.0 * n * numbers + _FILE_OVERHEAD, _JSON_PER_NUMBER * numbers + _JSON_OVERHEAD


def _writable(folder) -> bool:
    """Whether ``folder`` is missing or writable (a read-only cache is only read)."""
    return not os.path.isdir(folder) or os.access(folder, os.W_OK)


def _simulate(args) -> int:
    from .base.files import check_writable, to_netcdf
    from .case import make_case
    from .passage import simulate
    from .results import daf

    if args.out is not None:
        check_writable(args.out, "--out", folder_must_exist=True)  # no folder is created
        size = passage_bytes(make_case(**passage_options(args)))
        check_writable(args.out, "--out", folder_must_exist=True, size=size)  # a full disk fails now
    ds = simulate(**passage_options(args))
    d = daf(ds)
    if args.out is not None:
        to_netcdf(ds, args.out)
    if not args.quiet:
        for k in ("daf_contact", "daf_pad", "daf_primary", "max_contact_force", "contact_loss_time"):
            print(f"{k:>20s} = {float(d[k]):.4g} {d[k].attrs['units']}")
        print(f"{'wall time':>20s} = {ds.attrs['wall_time']:.3f} s")
        if args.out is not None:
            print(f"written {args.out}")
    return 0


def _parameters(sets):
    """The ``parameters`` of railbook.sweep from the --set flags (None if there are none)."""
    if not sets:
        return None
    from .studies import parse_set

    out = {}
    for words in sets:
        name, values = parse_set(words)
        if name in out:
            raise ValueError(f"--set {name}: the field is given twice")
        out[name] = values
    return out


def _sweep(args) -> int:
    from .base.files import check_folder, check_writable, to_netcdf
    from .cache import CacheFolder
    from .sweep import sweep

    speeds = parse_speeds(args.speeds)
    if args.out is not None:
        check_writable(args.out, "--out", folder_must_exist=True)  # no folder is created
    if args.out is not None or args.cache is not None:  # a full disk fails now, not after the work
        opts = passage_options(args, sweep=True)
        n, size, per_case = sweep_bytes(
            args.tracks, args.profiles, speeds, args.seeds, opts, _parameters(args.set)
        )
        if args.out is not None:
            check_writable(args.out, "--out", folder_must_exist=True, size=size)
        if args.cache is not None and per_case and _writable(args.cache):  # a read-only cache is
            check_folder(args.cache, "--cache", size=n * per_case, largest=per_case)  # only read
    cache = None if args.cache is None else CacheFolder(args.cache, "--cache")  # checked before computing
    ds = sweep(
        tracks=args.tracks,
        profiles=args.profiles,
        speeds=speeds,
        seeds=args.seeds,
        cache=cache,
        jobs=args.jobs,
        progress=False if args.quiet else None,
        parameters=_parameters(args.set),
        **passage_options(args, sweep=True),
    )
    if args.out is not None:
        to_netcdf(ds, args.out)
    if not args.quiet:
        dims = [d for d in ds["daf_contact"].dims if d not in ("speed", "realization")]
        m = ds[["daf_contact", "daf_pad", "daf_primary"]].max(("speed", "realization"))
        print(m.to_dataframe()[["daf_contact", "daf_pad", "daf_primary"]].round(3).to_string() if dims else m)
        if args.out is not None:
            print(f"written {args.out}")
    return 0


#: notebook parameters ``reproduce`` sets itself (from --out and --cache)
_SET_BY_REPRODUCE = {"output_dir": "--out", "cache_dir": "--cache", "interactive": "(always False)"}


def _reproduce(args) -> int:
    import ast

    from .base.files import check_folder

    params = {}
    for name, value in args.parameter or []:
        if not name.isidentifier():
            raise ValueError(f"-p {name!r} is not allowed; a notebook parameter is a Python name")
        if name in _SET_BY_REPRODUCE:
            raise ValueError(
                f"-p {name} is not allowed; reproduce sets it itself ({_SET_BY_REPRODUCE[name]})"
            )
        try:
            params[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
            params[name] = value
    check_folder(args.out, "--out")
    if args.cache is not None:
        check_folder(args.cache, "--cache")
    try:
        from .workbook.reproduce import reproduce

        failed = reproduce(
            args.names, out=args.out, cache=args.cache, parameters=params, quiet=args.quiet, jobs=args.jobs
        )
    except ModuleNotFoundError as exc:
        print(
            f"railbook reproduce: error: {exc} (install the notebooks extra: "
            "python3 -m pip install 'railbook[notebooks]')",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_FAILED if failed else 0


def _new(args) -> int:
    from .templates import write_template

    path = write_template(args.kind, args.name, topology=args.topology, out=args.out, what="--out")
    if not args.quiet:
        load = "load_vehicle" if args.kind == "vehicle" else "load_track"
        print(
            f'written {path}: fill in every source = "" and replace the values with yours; '
            f"the loader refuses an empty source (railbook.{load}({str(path)!r}))"
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    from ._version import __version__

    p = argparse.ArgumentParser(prog="railbook", description=__doc__)
    p.add_argument("--version", action="version", version=f"railbook {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    m = sub.add_parser("modes", help="print Tables 2 and 3 as railbook computes them, with the paper's")
    m.add_argument("--vehicle", default="hs17t")
    m.set_defaults(func=_modes)

    def common(q):
        q.add_argument("--out", help="netCDF file to write (checked before computing)")
        q.add_argument("--quiet", action="store_true", help="print nothing but errors")

    s = sub.add_parser("simulate", help="one passage (every option of railbook.simulate)")
    add_options(s)
    common(s)
    s.set_defaults(func=_simulate)

    w = sub.add_parser("sweep", help="tracks x profiles x speeds x seeds (x any option given several values)")
    add_options(w, sweep=True)
    w.add_argument(
        "--set",
        nargs="+",
        action="append",
        metavar="NAME=V1,V2,... [UNIT]",
        help="a design study: a track, rail, slab, vehicle or flat field as a dimension "
        "(railbook.studies), e.g. --set pad_stiffness=40,60,100 kN/mm; repeat for several",
    )
    w.add_argument("--cache", help="folder of finished cases (resume after an interruption)")
    w.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    common(w)
    w.set_defaults(func=_sweep)

    r = sub.add_parser("reproduce", help="run the figure notebooks with papermill")
    r.add_argument("names", nargs="*", help="notebook names (default: all)")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--cache", default=None, help="sweep cache folder (default: OUT/cache)")
    r.add_argument(
        "-p",
        "--parameter",
        nargs=2,
        action="append",
        metavar=("NAME", "VALUE"),
        help="a notebook parameter (refused if a notebook does not take it)",
    )
    r.add_argument("--jobs", type=int, default=None, help="notebooks run at once (default: all cores)")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(func=_reproduce)

    n = sub.add_parser(
        "new", help="write an annotated parameter file template (track, vehicle or line) to fill in"
    )
    n.add_argument("kind", choices=("track", "vehicle", "line"), help="what the file describes")
    n.add_argument("name", help="its name; the file is NAME.toml unless --out is given")
    n.add_argument(
        "--topology",
        default=None,
        help="tracks only: sleeper_on_ballast (default), ballast_series_foundation, ballast_mass or slab",
    )
    n.add_argument("--out", default=None, help="the file to write (default NAME.toml; never overwritten)")
    n.add_argument("--quiet", action="store_true", help="print nothing but errors")
    n.set_defaults(func=_new)

    e = sub.add_parser("explore", help="serve the explorer as a web app (voila) until Ctrl-C")
    from .explorer import server

    server.add_arguments(e)  # the explorer wing owns its flags
    e.set_defaults(func=server.main)
    return p


def _os_error(exc: OSError) -> str:
    """One line for an operating-system error: what, where."""
    what = exc.strerror or str(exc) or type(exc).__name__
    where = [f for f in (exc.filename, getattr(exc, "filename2", None)) if f]
    return f"{what}: {', '.join(map(str, where))}" if where else what


def _silence_stdout() -> None:
    """After a broken pipe on stdout: point it at /dev/null so the exit flush stays quiet."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
        os.close(fd)
    except (OSError, ValueError, AttributeError):
        pass


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    cmd = args.command
    # SIGTERM (kill, a batch scheduler) unwinds like Ctrl-C: finished cases stay in the cache,
    # pool workers are shut down; `explore` handles its signals itself
    handle = cmd != "explore" and threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if handle else None
    try:
        return args.func(args)
    except (ValueError, ParameterError) as exc:
        print(f"railbook {cmd}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout went away (`railbook modes | head -1`)
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as exc:
        print(f"railbook {cmd}: error: {_os_error(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        kept = " (finished cases are kept in the cache)" if getattr(args, "cache", None) else ""
        how = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        print(f"railbook {cmd}: {how}{kept}", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
    except Exception as exc:
        from concurrent.futures.process import BrokenProcessPool

        if not isinstance(exc, BrokenProcessPool):
            raise
        kept = "; finished cases are kept in the cache: run it again to resume" if args.cache else ""
        print(
            f"railbook {cmd}: error: a worker process died (killed, or out of memory?){kept}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    finally:
        if handle:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
