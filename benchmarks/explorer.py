"""Explorer update (issue 12.3): from a control change to the redrawn figure, kernel side.

Single passage, ballast, quarter bogie, D1, 300 km/h, warm (numba compiled, the track's
factorisation and the profiles loaded, the figure built): the time of setting a control's
value, which runs the explorer's whole callback (the passage, its DAFs, the figure redrawn
and encoded as PNG, the image and the status line set). The control is the realisation
(seed), toggled between two seeds with an in-memory passage cache of one, so that every
update computes a new passage at 300 km/h. The median of the updates is the figure; the
passage / figure split, a speed step (300 <-> 310 km/h) and a repeated setting (from the
memory cache, the figure only) are printed beside it. Browser side: tests/test_browser.py
prints the time from a key press on the speed slider to the new figure in the page.

Run: python benchmarks/explorer.py
"""

import statistics
import tempfile
import time

import matplotlib

matplotlib.use("Agg")

from _common import report  # noqa: E402

from railbook.explorer.app import Explorer  # noqa: E402

#: updates timed per variant [-]
N_UPDATES = 12


def _time_updates(ex, control, values, n=N_UPDATES):
    """Seconds of each of n updates setting ``control`` to the values in turn, and the
    explorer's own split (passage, figure) and redraw kind of each."""
    rows = []
    for i in range(n):
        v = values[i % len(values)]
        t0 = time.perf_counter()
        control.value = v
        rows.append((time.perf_counter() - t0, ex.timings["passage"], ex.timings["figure"], ex.redrawn))
        if ex.errors:
            raise RuntimeError(ex.errors[-1])
    return rows


def _summary(name, rows):
    total = statistics.median(r[0] for r in rows)
    passage = statistics.median(r[1] for r in rows)
    figure = statistics.median(r[2] for r in rows)
    blits = sum(not r[3] for r in rows)
    print(
        f"  {name:<44s} median {total:.3f} s (passage {passage:.3f} s, figure {figure:.3f} s; "
        f"min {min(r[0] for r in rows):.3f}, max {max(r[0] for r in rows):.3f} s; "
        f"{blits}/{len(rows)} updates redrew only the curves)",
        flush=True,
    )
    return total, passage, figure


def main():
    with tempfile.TemporaryDirectory(prefix="railbook-bench-explorer-") as cache:
        ex = Explorer(
            track="ballast",
            model="quarter_bogie",
            speed=300.0,
            profile="D1",
            seed=1,
            cache_dir=cache,
            jobs=1,
            cache_size=1,
        )
        ex.update()
        _time_updates(ex, ex.seed, (2, 1), n=4)  # warm: both seeds' profiles and the figure
        rows = _time_updates(ex, ex.seed, (2, 1))
        total, passage, figure = _summary("seed 1 <-> 2 at 300 km/h (a new passage each)", rows)
        _time_updates(ex, ex.speed, (310.0, 300.0), n=4)  # warm: the factorisation at 310 km/h
        _summary("speed 300 <-> 310 km/h (a new passage each)", _time_updates(ex, ex.speed, (310.0, 300.0)))
        ex.close()
        ex = Explorer(track="ballast", speed=300.0, profile="D1", cache_dir=cache, jobs=1)  # cache of 64
        ex.update()
        _time_updates(ex, ex.speed, (310.0, 300.0), n=2)
        _summary(
            "speed 300 <-> 310 km/h, repeated (from memory)", _time_updates(ex, ex.speed, (310.0, 300.0))
        )
        ex.close()
    report("explorer_update", total, passage=round(passage, 4), figure_s=round(figure, 4))


if __name__ == "__main__":
    main()
