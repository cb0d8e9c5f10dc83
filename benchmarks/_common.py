"""Shared by the benchmark scripts: the targets, and one line per figure (measured, target,
last recorded value, and the same figure measured on release 0.2 in the same run where 0.2
has the feature), appended with the machine to benchmarks/results/benchmarks.csv.

The "before" figures run in fresh processes on a tree of release 0.2 (``git worktree add
/tmp/base b7d7dc2``, or any folder given by $RAILBOOK_BEFORE), outside this repository; without
one they are left out. A tree other than 0.2 is named by $RAILBOOK_BEFORE_LABEL (its commit),
which labels its figures and rows.
"""

import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from railbook.workbook import benchmark

RESULTS = Path(__file__).resolve().parent / "results" / "benchmarks.csv"
#: a tree of railbook 0.2 (commit b7d7dc2), for the figures before
BEFORE = Path(os.environ.get("RAILBOOK_BEFORE", "/tmp/base"))

#: figure -> (target, unit, direction): the measured value must be below ("max") the target
TARGETS = {
    "passage_ballast_D2_360": (0.12, "s", "max"),
    "passage_rheda2000_D2_360": (0.12 * 1204 / 753, "s", "max"),  # in proportion to the DOFs
    "passage_aftrav_D2_360": (0.12 * 1156 / 753, "s", "max"),
    "profile_synthesis_D2": (0.05, "s", "max"),
    "train_4cars_ballast_300": (3.0, "s", "max"),
    "import_railbook": (0.5, "s", "max"),
    "first_passage_cold_cache": (3.0, "s", "max"),
    "table7_cold_cache_2_cores": (8.0, "s", "max"),
    "table7_cached_rerun": (2.0, "s", "max"),
    "sweep_overhead_per_passage": (0.15, "1", "max"),
    "explorer_update": (0.3, "s", "max"),
    "reproduce_cold_cache": (90.0, "s", "max"),
    # issue "Cost that grows with the work"
    "profile_csv_2M_rows": (2.0, "s", "max"),
    "line_200m_per_metre_vs_uniform": (1.1, "1", "max"),
    "line_1km_per_metre_vs_100m": (1.1, "1", "max"),
    "lanes_16_per_passage_vs_single": (0.25, "1", "max"),
    "realisations_1e4_daf_9_speeds": (180.0, "s", "max"),
    "random_response_per_speed": (0.05, "s", "max"),
    "settle_10y_100_trains_200m": (120.0, "s", "max"),
}


def _recorded() -> list:
    """The rows recorded so far (none before the first)."""
    if not RESULTS.exists():
        return []
    with open(RESULTS, newline="") as fh:
        return list(csv.DictReader(fh))


def _last(rows, name):
    """This tree's last row of ``name`` (the "before" of a run is not what this tree measured)."""
    mine = [r for r in rows if (r.get("figure"), r.get("measured_on")) == (name, "this tree")]
    return mine[-1] if mine else None


def has_before() -> bool:
    """Whether a tree of release 0.2 is there to measure the figures before."""
    return (BEFORE / "railbook" / "__init__.py").exists()


def before(code: str, timeout: float = 1800.0, env: dict | None = None):
    """The number the Python ``code`` prints last, run on release 0.2 in a fresh process in a
    temporary folder (None without a 0.2 tree)."""
    if not has_before():
        return None
    full = {**os.environ, **(env or {}), "PYTHONPATH": str(BEFORE)}
    with tempfile.TemporaryDirectory(prefix="railbook-before-") as tmp:
        out = subprocess.run(
            [sys.executable, "-c", code], cwd=tmp, env=full, capture_output=True, text=True, timeout=timeout
        )
    if out.returncode:
        print(f"  (0.2 could not measure it: {out.stderr.strip().splitlines()[-1:]})", flush=True)
        return None
    return float(out.stdout.split()[-1])


#: a figure taken while a fixed pure-Python loop (:func:`host_loop`) runs this many times slower
#: than its median over the rows recorded on the same processor is flagged: a shared machine
#: slowed some 1.5 to 2.5 times for everything while its load average stayed below 1
SLOW_HOST = 1.3


def host_loop(repeat: int = 3) -> float:
    """[s] the best of ``repeat`` runs of 10^6 pure-Python additions: the host's own speed,
    timed beside every figure (recorded as ``host_loop_s``)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        total = 0
        for i in range(10**6):
            total += i
        best = min(best, time.perf_counter() - t0)
    return best


def _usual_host_loop(rows, cpu: str):
    """The median host_loop_s of the ``rows`` recorded on ``cpu`` (None before any)."""
    v = sorted(float(r["host_loop_s"]) for r in rows if r.get("host_loop_s") and r.get("cpu") == cpu)
    return v[len(v) // 2] if v else None


def report(name, value, before=None, note="", before_label=None, **extra):
    """Print a figure next to its target, the last recorded value and (``before``) the same
    figure measured on release 0.2 (or the tree ``before_label`` names) in this run; record them."""
    if before_label is None:  # the tree $RAILBOOK_BEFORE holds, as $RAILBOOK_BEFORE_LABEL names it
        before_label = os.environ.get("RAILBOOK_BEFORE_LABEL", "0.2")
    target, unit, _ = TARGETS[name]
    recorded = _recorded()
    last = _last(recorded, name)
    ok = "ok" if value <= target else "ABOVE TARGET"
    prev = f"  (last: {float(last['value']):.3g} {unit}, {last['date']}, {last['commit']})" if last else ""
    was = f"  {before_label}: {before:.3g} {unit}" if before is not None else ""
    load = os.getloadavg()[0]  # other work on the machine: the figures are only as good as this is low
    host, usual = host_loop(), _usual_host_loop(recorded, benchmark.cpu_name())
    slow = ""
    if usual is not None and host > SLOW_HOST * usual:
        slow = f"  HOST SLOW: its loop {host:.3g} s against {usual:.3g} s usually, not comparable"
    line = f"{name:<34s} {value:10.3g} {unit:<2s} target <= {target:<8.3g} {ok}{was}"
    print(f"{line}  [load {load:.1f}]{prev}{note}{slow}", flush=True)
    row = {
        "figure": name,
        "value": value,
        "target": target,
        "unit": unit,
        "load_average": round(load, 2),
        "host_loop_s": round(host, 4),
    }
    taken = sorted(set(extra) & {*row, "measured_on"})
    if taken:  # (explorer.py's figure=... once wrote its seconds over the figure's name)
        raise ValueError(f"report({name!r}): {taken} name the row's own columns; call them otherwise")
    rows = [{**row, "measured_on": "this tree", **extra}]
    if before is not None:
        rows.append({**row, "value": before, "measured_on": before_label})
    benchmark.record(RESULTS, rows)
    return value
