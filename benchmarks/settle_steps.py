"""The closed loop's steps against its accuracy (docs/model.md, "Settlement", the loop):
a 70 m ballast -> Rheda 2000 line under 60 trains a day (hs17t, full car, 300 km/h, smooth
rail), 30 days; the largest final settlement next to the slab and the steps of the default
step (linearly implicit, 10 % force control, 0.5 mm bound; and 1 mm), of tighter and looser
force controls, and of the explicit step with the 5 % control it needs (1 mm bound); with
--reference, the bound alone from 1 mm down to 0.0625 mm for both schemes (the implicit one
at 0.0625 mm is the converged reference). Prints one line per run; takes about a minute
(three with --reference).

Run: python benchmarks/settle_steps.py [--reference]
"""

import argparse
import time

import railbook as rb


def run(line, law, traffic, **kw):
    t0 = time.perf_counter()
    ds = rb.settle(line, traffic, law, 30.0, progress=False, **kw)
    s = ds["settlement"].isel(day=-1)
    print(
        f"{kw}: largest settlement {float(s.max()) * 1e3:.3f} mm, {ds.attrs['steps']} steps "
        f"({ds.attrs['rejected_steps']} rejected), {time.perf_counter() - t0:.1f} s",
        flush=True,
    )
    return ds


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reference", action="store_true", help="the bound-only runs too")
    a = p.parse_args(argv)
    line = rb.join_tracks([("ballast", 35.0), ("rheda2000", 35.0)])
    law = {
        "ballast": rb.varandas(),
        "rheda2000": rb.li_selig(support_width=0.65, support_length=1.4, depth=0.8),
    }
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
