"""Cost that grows with the work, per passage (warm, one core, best of three, the two sides of
each ratio interleaved):

- a 200 m line, ballast -> Rheda 2000 (railbook.join_tracks), at 300 km/h, window="auto":
  seconds per metre of run against the mean of its segments' uniform tracks, ballast and
  Rheda 2000, half the route each (target within 10 %);
- a 1 km ballast line against a 100 m one, window="auto": seconds per metre (within 10 %;
  where the run-in of the passage needs more than 100 m, the shortest line that holds it);
- 16 realisations integrated together as lanes (railbook.passage.run_lanes, as the engine's
  groups run them) against one passage alone: time per passage (target <= 0.25 x).

Release 0.2 has none of these (no lines, no window, no lanes). Run: python benchmarks/lines.py
"""

import time

from _common import report

import railbook as rb
from railbook import passage
from railbook.case import make_case

SPEED = 300.0


def best(fns, repeat=3):
    """The best time [s] of each function in ``fns``, interleaved: one warm-up call each, then
    ``repeat`` rounds that call every function once. A ratio of two of them then compares runs
    made side by side, so that a change in the machine's load between them (this host's
    reference loop varies by 2 times over a session) moves both sides alike."""
    for f in fns:
        f()
    t = [float("inf")] * len(fns)
    for _ in range(repeat):
        for k, f in enumerate(fns):
            t0 = time.perf_counter()
            f()
            t[k] = min(t[k], time.perf_counter() - t0)
    return t


def metres(case):
    """[m] the train runs: the route from x_start to x_end and the run-in before it (the
    run-in's metres cost what the route's do, and lines take theirs on the line itself)."""
    return case.x_end - case.x_start + case.run_in


def per_metre(cases, repeat=3):
    """[s/m] per metre the train runs, for each case, interleaved (:func:`best`)."""
    t = best([lambda c=c: passage.run(c) for c in cases], repeat)
    return [tk / metres(c) for tk, c in zip(t, cases)]


def line_case(segments, **kw):
    return make_case(track=rb.join_tracks(segments), speed=SPEED, window="auto", **kw)


def main():
    line = line_case([("ballast", 100.0), ("rheda2000", 100.0)])
    # the uniform tracks of its two segments, half the route each: a metre of Rheda 2000
    # holds more DOFs than one of ballast (its slab), whatever the line
    uniform = [make_case(track=t, speed=SPEED, window="auto") for t in ("ballast", "rheda2000")]
    a, *b = per_metre([line, *uniform])
    report(
        "line_200m_per_metre_vs_uniform",
        a / (0.5 * (b[0] + b[1])),
        line_ms_per_m=round(1e3 * a, 3),
        uniform_ms_per_m=round(1e3 * b[0], 3),
        rheda_ms_per_m=round(1e3 * b[1], 3),
        run_m=round(metres(line), 1),
    )
    km = line_case([("ballast", 1000.0)])
    short, note = None, ""
    for length in (100.0, 150.0, 200.0, 300.0):
        try:
            short = line_case([("ballast", length)])
            break
        except ValueError:
            note = f"  ({length:g} m too short for the passage's run-in)"
    if short is None:
        print("line_1km_per_metre_vs_100m: no short line holds the passage", flush=True)
    else:
        a, b = per_metre([km, short])
        length = short.track.length
        note = f"  (against {length:g} m){note}" if length != 100.0 else ""
        report(
            "line_1km_per_metre_vs_100m",
            a / b,
            note=note,
            km_ms_per_m=round(1e3 * a, 3),
            short_ms_per_m=round(1e3 * b, 3),
            short_m=length,
        )
    cases = [make_case(track="ballast", profile="D2", speed=360.0, seed=s) for s in range(1, 17)]
    one, lanes = best([lambda: passage.run(cases[0]), lambda: passage.run_lanes(cases)])
    lanes /= len(cases)
    report(
        "lanes_16_per_passage_vs_single",
        lanes / one,
        single_s=round(one, 4),
        lane_s=round(lanes, 4),
        window=str(cases[0].window),
    )


if __name__ == "__main__":
    main()
