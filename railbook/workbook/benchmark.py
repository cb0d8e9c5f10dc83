"""Measured cost of railbook's computations: the code behind ``benchmarks/`` and the
performance notebook.

Every function times real calls (best of ``repeat`` after a warm-up call, so the numba
cache and the factorisations are loaded) and returns plain numbers; ``record`` appends them,
with the machine they were measured on, to a CSV file so that a change can be compared with
the last run.
"""

from __future__ import annotations

import csv
import datetime
import io
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..base.files import write_atomic


def cpu_name() -> str:
    """The processor's model name (/proc/cpuinfo), else what platform knows of it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """What the numbers were measured on: CPU, cores, Python and library versions, commit."""
    import numba
    import scipy

    from .._version import __version__

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).parent,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "cpu": cpu_name(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "railbook": __version__,
        "commit": commit,
    }


def best_time(f, repeat: int = 3) -> float:
    """Best wall time [s] of ``repeat`` calls of f(), after one warm-up call."""
    f()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return float(best)


def passage(repeat: int = 3, **kwargs) -> dict:
    """Seconds per passage of ``simulate(**kwargs)`` (warm), with its steps, DOFs and wheels.

    The random profile of a seed is synthesised once per process and kept, as in a sweep;
    ``new_profile_s`` adds what a passage on a fresh seed costs for it. ``ops_per_step`` is a
    count that does not depend on the machine: the multiply-adds of the track's part of one
    step, the product with the stiffness (its nonzeros) and the banded forward and back
    substitution (2 n_dof (bandwidth + 1)).
    """
    from ..case import make_case
    from ..passage import run
    from ..track import track_model

    case = make_case(**kwargs)
    seconds = best_time(lambda: run(case), repeat)
    tm = track_model(case.track, case.elements_per_bay)
    return {
        "seconds": seconds,
        "steps": case.n_steps,
        "dof": tm.n_dof,
        "wheels": case.vehicle_model().n_wheels,
        "us_per_step": 1e6 * seconds / case.n_steps,
        "ops_per_step": int(tm.K.nnz + 2 * tm.n_dof * (tm.bandwidth + 1)),
    }


def profile_synthesis(band="D2", repeat: int = 3) -> float:
    """Seconds to synthesise the default 120 m profile of a band for a new seed."""
    from ..irregularity import irregularity

    seeds = iter(range(10_000, 10_100))
    return best_time(lambda: irregularity(band, seed=next(seeds)), repeat)


def cold_start(code: str = "import railbook as rb; rb.simulate(profile='D2')") -> float:
    """Wall time [s] of ``code`` in a fresh Python process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)
        return time.perf_counter() - t0


def import_time(repeat: int = 3) -> float:
    """Best wall time [s] of ``import railbook`` in a fresh process (numba cache warm)."""
    code = "import time; t = time.perf_counter(); import railbook; print(time.perf_counter() - t)"
    return min(
        float(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout)
        for _ in range(repeat)
    )


def scaling(
    repeat: int = 2,
    lengths=(90.0, 180.0, 360.0),
    elements_per_bay=(2, 4, 8),
    trains=(("quarter_bogie", 1), ("bogie", 1), ("car", 1), ("car", 2), ("car", 4)),
    speeds=(200.0, 280.0, 360.0),
    bands=("D1", "D2"),
) -> list[dict]:
    """Cost of a passage against the size of the work: model length and elements per bay
    (DOFs; ballast, D2, 360 km/h), number of wheels (one 280 m ballast model and one 90 m run
    of the reference point, D1, 300 km/h: the quarter bogie to a 16-wheel train), and speed
    and band (steps). Rows of :func:`passage` plus what was varied."""
    import dataclasses

    from ..parameter_files import load_track

    rows = []
    ballast = load_track("ballast")
    for length in lengths:
        trk = dataclasses.replace(ballast, length=length)
        rows.append(
            {"vary": "length", "value": length, **passage(repeat, track=trk, speed=360.0, profile="D2")}
        )
    for epb in elements_per_bay:
        rows.append(
            {
                "vary": "elements_per_bay",
                "value": epb,
                **passage(repeat, speed=360.0, profile="D2", elements_per_bay=epb),
            }
        )
    long = dataclasses.replace(ballast, length=280.0)  # one model for all: only the wheels vary
    for model, cars in trains:
        x = {} if model == "car" else {"x_start": -100.0, "x_end": 100.0}  # the same run length
        rows.append(
            {
                "vary": "wheels",
                "value": f"{model} x {cars}",
                **passage(repeat, track=long, model=model, cars=cars, speed=300.0, profile="D1", **x),
            }
        )
    for v in speeds:
        for b in bands:
            rows.append({"vary": "speed_band", "value": f"{v:g} {b}", **passage(repeat, speed=v, profile=b)})
    return rows


def fit_exponent(x, y) -> tuple[float, float]:
    """Least-squares fit y = a x^p in log-log: (p, a)."""
    p, loga = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return float(p), float(np.exp(loga))


def record(path, rows: list[dict], **context) -> Path:
    """Append result rows, each with the machine and ``context``, to a CSV file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = machine()
    full = [{**info, **context, **r} for r in rows]
    fields = list(dict.fromkeys(k for r in full for k in r))
    old = []
    if path.exists():
        with open(path, newline="") as fh:
            old = list(csv.DictReader(fh))
        fields = list(dict.fromkeys(list(old[0]) + fields)) if old else fields
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=fields)
    w.writeheader()
    for r in old + full:
        w.writerow(r)
    return write_atomic(path, text.getvalue().encode())  # never half a file
