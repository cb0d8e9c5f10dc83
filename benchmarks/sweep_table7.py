"""The Table 7 sweep: 3 tracks x D1, D2 x 200-360 km/h (step 20) x 5 realisations = 270
passages (the paper's passage, run_in=0), on all cores from an empty cache (the numba cache
warm: one passage of each track first), then rerun from the cache; and the sweep's overhead:
core-seconds per passage against the same passages run one by one. The cold sweep also on
release 0.2 in the same run.

Run: python benchmarks/sweep_table7.py [--jobs N]
"""

import argparse
import os
import tempfile
import time

from _common import before, report

import railbook as rb
from railbook.workbook import benchmark

KW = dict(
    tracks=("ballast", "rheda2000", "aftrav"),
    profiles=("D1", "D2"),
    speeds=range(200, 361, 20),
    seeds=(1, 2, 3, 4, 5),
)
#: the paper's passage, as notebooks/table7.ipynb runs it (0.2 had no run-in)
NEW = dict(run_in=0.0)


#: the cold sweep on release 0.2 (its rb.sweep), the numba cache warmed first the same way; on
#: a tree whose sweep has a run-in, without it, as here (0.2 had none)
_BEFORE = """
import inspect, tempfile, time, railbook as rb
KW = {kw!r}
if "run_in" in inspect.signature(rb.sweep).parameters:
    KW["run_in"] = 0.0
rb.sweep(**{{**KW, "profiles": ("D2",), "speeds": (360.0,), "seeds": (1, 2)}}, jobs=1, progress=False)
with tempfile.TemporaryDirectory() as cache:
    t0 = time.perf_counter()
    rb.sweep(**KW, jobs={jobs}, cache=cache, progress=False)
    print(time.perf_counter() - t0)
"""


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--jobs", type=int, default=None)
    args = p.parse_args(argv)
    jobs = args.jobs or os.cpu_count()
    kw = {**KW, "speeds": tuple(float(v) for v in KW["speeds"])}
    rb.sweep(
        **{**kw, **NEW, "profiles": ("D2",), "speeds": (360.0,), "seeds": (1, 2)}, jobs=1, progress=False
    )
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        ds = rb.sweep(**KW, **NEW, jobs=jobs, cache=cache, progress=False)
        cold = time.perf_counter() - t0
        n = ds.daf_contact.size
        was = before(_BEFORE.format(kw=kw, jobs=jobs))
        report("table7_cold_cache_2_cores", cold, before=was, passages=n, jobs=jobs)
        t0 = time.perf_counter()
        rb.sweep(**KW, **NEW, jobs=jobs, cache=cache, progress=False)
        report("table7_cached_rerun", time.perf_counter() - t0)
    # core-seconds per passage in a sweep vs single passages: a 20-passage ballast sweep
    small = dict(tracks=("ballast",), profiles=("D1", "D2"), speeds=(300.0, 360.0), seeds=range(1, 6))
    single = sum(
        benchmark.passage(repeat=1, track="ballast", speed=v, profile=b, seed=s)["seconds"]
        for b in small["profiles"]
        for v in small["speeds"]
        for s in small["seeds"]
    )
    t0 = time.perf_counter()
    rb.sweep(**small, jobs=jobs, progress=False)
    core_s = (time.perf_counter() - t0) * jobs
    report("sweep_overhead_per_passage", core_s / single - 1.0, single_s=single, sweep_core_s=core_s)
    print(ds[["daf_contact", "daf_pad"]].max(("speed", "realization")).to_dataframe().round(3))


if __name__ == "__main__":
    main()
