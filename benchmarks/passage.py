"""Seconds per passage and steps per second for each vehicle model and track type.

Run: python benchmarks/passage.py  (one process, one core; compiled code warmed up first)
"""

import time

import railbook as rb


def best_of(n, **kw):
    best = None
    for _ in range(n):
        t0 = time.perf_counter()
        ds = rb.simulate(**kw)
        dt = time.perf_counter() - t0
        best = dt if best is None or dt < best else best
    return best, ds.sizes["time"] - 1


def main():
    rb.simulate(profile="D2")  # compile / load the numba cache
    print(f"{'track':<15} {'model':<15} {'profile':<7} {'s/passage':>10} {'steps/s':>10}")
    for track in rb.list_tracks():
        for model in rb.MODELS:
            for profile in ("D1", "D2"):
                rb.simulate(track=track, model=model, profile=profile)  # factorisation cached
                t, steps = best_of(3, track=track, model=model, profile=profile, speed=360.0)
                print(f"{track:<15} {model:<15} {profile:<7} {t:10.3f} {steps / t:10.0f}")


if __name__ == "__main__":
    main()
