"""Settlement in a closed loop: 100 trains a day (hs17t, 8 cars, 300 km/h, D1) on a 200 m
ballast -> Rheda 2000 transition (railbook.settle, Varandas et al. on the ballast, Li & Selig
under the slab), with its default steps (linearly implicit, 0.5 mm bound, 10 % force control;
or --no-force-control: bounded by the largest settlement increment alone); a fresh process,
warm numba cache. The figure is the issue's (10 years, --days 3650); --days measures a shorter
run (printed with its seconds per day, not recorded).
Where $RAILBOOK_BEFORE holds a tree with railbook.settle, the same run there too, in the
same benchmark run (labelled $RAILBOOK_BEFORE_LABEL, e.g. its commit); each run says which
railbook it imported. A tree whose defaults take far longer (0.3.0 before its implicit step:
24 days in 91 s) is better compared with --days.

Run: python benchmarks/settle.py [--days D] [--no-force-control]
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from _common import BEFORE, report

CODE = """
import time
import railbook as rb
line = rb.join_tracks([("ballast", 100.0), ("rheda2000", 100.0)])
law = {{
    "ballast": rb.varandas(),
    "rheda2000": rb.li_selig(support_width=0.65, support_length=1.4, depth=0.8),
}}
traffic = rb.traffic(per_day=100)
rb.simulate(model="car", profile="smooth")  # numba's cache loaded before the clock starts
t0 = time.perf_counter()
ds = rb.settle(line, traffic, law, {days!r}, progress=False{extra})
seconds = time.perf_counter() - t0
largest = float(ds["settlement"].isel(day=-1).max())
print(rb.__file__, ds.attrs["steps"], ds.attrs["rejected_steps"], largest, seconds)
"""


def measure(tree: Path, days: float, force_control: bool):
    """(steps, rejected steps, largest settlement [m], seconds) of the run on ``tree``."""
    code = CODE.format(days=days, extra="" if force_control else ", max_force_change=None")
    env = {**os.environ, "PYTHONPATH": str(tree)}
    # run from a folder of its own: from a checkout's root, "-c" would import that checkout's
    # railbook before PYTHONPATH's
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            [sys.executable, "-c", code], cwd=tmp, env=env, capture_output=True, text=True, check=False
        )
    if out.returncode:
        raise RuntimeError(f"the run on {tree} failed: {out.stderr.strip().splitlines()[-1:]}")
    steps, rejected, largest, seconds = out.stdout.split()[-4:]
    print(f"  ({tree}: railbook from {out.stdout.split()[-5]})", flush=True)
    return int(steps), int(rejected), float(largest), float(seconds)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--days", type=float, default=3650.0, help="days of traffic (the figure's: 3650)")
    p.add_argument(
        "--no-force-control",
        action="store_true",
        help="steps bounded by the settlement increment alone (max_force_change=None)",
    )
    a = p.parse_args(argv)
    fc = not a.no_force_control
    steps, rejected, largest, seconds = measure(Path(__file__).resolve().parents[1], a.days, fc)
    was = None
    if (BEFORE / "railbook" / "design" / "settle.py").exists():
        was = measure(BEFORE, a.days, fc)
        print(f"  before ({BEFORE}): {was[0]} steps ({was[1]} rejected), largest {was[2] * 1e3:.2f} mm")
    if a.days != 3650.0:  # not the figure: printed, not recorded
        was_text = f", before {was[3]:.1f} s" if was is not None else ""
        print(f"settle {a.days:g} days: {seconds:.1f} s{was_text} ({seconds / a.days:.3g} s a day)")
    else:
        report(
            "settle_10y_100_trains_200m",
            seconds,
            before=None if was is None else was[3],
            before_label=os.environ.get("RAILBOOK_BEFORE_LABEL", "before"),
            force_control=int(fc),
            steps=steps,
            rejected=rejected,
            max_settlement_mm=round(largest * 1e3, 2),
        )
    print(f"  {steps} steps ({rejected} rejected), largest settlement {largest * 1e3:.2f} mm", flush=True)


if __name__ == "__main__":
    main()
