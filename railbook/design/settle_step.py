"""One step of the settlement loop (railbook.design.settle): its days and its settlement.

A step holds the passage's peak support forces ``F`` (per traffic type and sleeper) and lets
the law settle the sleepers by the increment ``ds`` of ``cycles`` axle passes. Two schemes:

- **explicit** (``scheme="explicit"``): the law sees the forces of the step's start,
  ``ds = Delta(F)``. Where the support changes, a sleeper that settles more than its
  neighbours sheds its load onto them; a step longer than that exchange's time scale
  overshoots into a saw-tooth of hanging sleepers (docs/model.md, "Settlement").
- **linearly implicit** (``scheme="implicit"``, the default): the law sees the forces of the
  step's end as the track's statics predicts them, ``ds = Delta(F + J ds)``, ``J`` the
  sensitivity of every support's force to the surface levels of the others
  (:meth:`railbook.design.settled_track.SettledTrack.force_sensitivity`: the supports in
  contact, as under a wheel; a uniform settlement changes no force, ``J 1 = 0``). The
  equation is solved by Newton's method with the law's derivative ``D = dDelta/dF`` frozen
  (a banded solve of ``(I - D J) d = r`` per iteration). The exchange of load between
  neighbours is then stable for any step (it is a diffusion: implicit Euler damps all of it),
  and what ``J`` leaves out (the dynamics: a dip's dynamic load, a void's impact) stays
  explicit, measured by the step control as the next passage's departure from the forces
  predicted.

The step's days are chosen so that the largest increment over the sleepers is the bound
(:func:`step`), a log-log regula falsi on the days.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SCHEMES", "Sensitivity", "force_change", "increments", "step"]

#: the step schemes of railbook.settle (module docstring)
SCHEMES = ("implicit", "explicit")
#: trials of a step's days; a step is taken as soon as its largest increment lies
#: within STEP_FILL of the bound
BISECTIONS, STEP_FILL = 60, 0.97
#: Newton iterations of an implicit step at most, and their tolerance relative to the bound
NEWTON, NEWTON_TOL = 8, 1e-3
#: the force shift of the law's derivative (forward difference), relative to the mean force
DERIVATIVE_SHIFT = 1e-3
#: a sleeper whose peak support force is below this fraction of the mean peak is one no wheel
#: reaches (a hanging sleeper's void deeper than the rail's deflection): left out of the
#: force control (:func:`force_change`) and of the implicit coupling
UNREACHED = 0.02


class Sensitivity:
    """The banded sensitivity ``J`` [N/m] of the supports' forces to their surfaces' levels.

    Parameters
    ----------
    J : ndarray (n, n)  [N/m]  dF_i / dlevel_j
    rel_tol : float  entries below this fraction of the largest diagonal one are dropped
        (they decay within a few sleepers: the rail's bending)
    """

    def __init__(self, J, rel_tol=1e-6):
        n = J.shape[0]
        scale = float(np.max(np.abs(np.diag(J))))
        i, j = np.nonzero(np.abs(J) > rel_tol * scale)
        m = int(np.max(np.abs(i - j))) if len(i) else 0
        self.m, self.n = m, n
        # each diagonal d: the columns j = lo .. hi - 1 with row i = j + d inside, in band
        # storage of scipy.linalg.solve_banded (ab[m + i - j, j] = J[i, j])
        self._diagonals = [(d, slice(max(0, -d), min(n, n - d))) for d in range(-m, m + 1)]
        self.band = np.zeros((2 * m + 1, n))
        for d, j in self._diagonals:
            idx = np.arange(j.start, j.stop)
            self.band[m + d, j] = J[idx + d, idx]

    @staticmethod
    def _rows(d, j) -> slice:
        """The rows i = j + d of the columns ``j`` (a slice)."""
        return slice(j.start + d, j.stop + d)

    def apply(self, x) -> np.ndarray:
        """J x [N] for x [m] (n,)."""
        out = np.zeros(self.n)
        for d, j in self._diagonals:
            out[self._rows(d, j)] += self.band[self.m + d, j] * x[j]
        return out

    def solve(self, D, r) -> np.ndarray:
        """(I - diag(D) J)^-1 r."""
        import scipy.linalg

        m = self.m
        ab = np.zeros_like(self.band)
        for d, j in self._diagonals:
            ab[m + d, j] = -D[self._rows(d, j)] * self.band[m + d, j]
        ab[m] += 1.0
        return scipy.linalg.solve_banded((m, m), ab, r, check_finite=False)


def increments(groups, row, forces, cycles, n, names=None):
    """(settlement increment [m] (n,), the laws' states after it) under ``forces`` [N];
    ``names`` the traffic types' names, for a law's refusal (default: their indices)."""
    ds, states = np.zeros(n), []
    for (p, idx), state in zip(groups, row["states"]):
        try:
            # Law.increment's checks, named at the line's sleeper (not the group's) and the
            # traffic type by its name; the state is the loop's own, from the law
            labels = {"traffic": names, "sleeper": idx}
            d, st = p._checked_step(state, forces[:, idx], cycles, len(idx), labels)
        except ValueError as exc:
            raise ValueError(
                f"at day {row['day']:g}, the law {type(p).__name__} refuses the forces: {exc}"
            ) from None
        ds[idx] = d
        states.append(st)
    return ds, states


def _implicit(groups, row, forces, cycles, n, J: Sensitivity, bound: float, names=None):
    """(ds, states, forces predicted at the step's end) of ds = Delta(F + J ds)."""
    g0, _ = increments(groups, row, forces, cycles, n, names)
    mean = float(np.mean(forces))
    eps = DERIVATIVE_SHIFT * mean if mean > 0 else 1.0
    reached = np.min(forces, axis=0) >= UNREACHED * mean
    try:
        g1, _ = increments(groups, row, forces + eps, cycles, n, names)
        slope = (g1 - g0) / eps
    except ValueError:  # the shifted forces beyond a law's range (its max_force): downward
        g1, _ = increments(groups, row, np.maximum(forces - eps, 0.0), cycles, n, names)
        slope = (g0 - g1) / eps
    D = np.where(reached, slope, 0.0)
    ds = J.solve(D, g0)
    for _ in range(NEWTON):
        pred = np.maximum(forces + np.where(reached, J.apply(ds), 0.0)[None, :], 0.0)
        try:
            g, states = increments(groups, row, pred, cycles, n, names)
        except ValueError:  # forces beyond the law's range: a step far too long
            return None, None, pred
        r = g - ds
        if np.max(np.abs(r)) <= NEWTON_TOL * bound:
            break
        ds = ds + J.solve(D, r)
    return g, states, pred  # the law's own increment at the forces predicted


def step(groups, row, per_day, remaining, bound, n, guess=None, J=None, names=None):
    """(days, settlement increment [m], law states, forces predicted at the step's end [N]) of
    the next step: its largest increment at most ``bound`` [m] (and at least STEP_FILL of it),
    or the remaining days if they settle less; ``J`` (a :class:`Sensitivity`): implicit,
    None: explicit (the forces predicted are the step's start's); ``names`` the traffic types'
    names (a law's refusal names them).

    The largest increment m(dt) grows with the days dt (every law's settlement grows with the
    cycles), about as a power of them: the next trial is the power law through the bracket's
    ends (log-log regula falsi; from the upper end alone, through its last two trials, or the
    step before's days ``guess``), kept strictly inside the bracket, else its geometric mean."""
    forces = row["peak"]

    def trial(dt):
        if J is None:
            ds, states = increments(groups, row, forces, per_day * dt, n, names)
            return float(ds.max()), ds, states, forces
        ds, states, pred = _implicit(groups, row, forces, per_day * dt, n, J, bound, names)
        return (math.inf if ds is None else float(ds.max())), ds, states, pred

    m, *out = trial(remaining)
    if m <= bound:
        return (remaining, *out)
    target = 0.5 * (1.0 + STEP_FILL) * bound
    lo, hi, his = None, (remaining, m), [(remaining, m)]
    dt = guess if guess is not None and 0.0 < guess < remaining else None
    for _ in range(BISECTIONS):
        if dt is None:
            # (a trial beyond the law's forces has m = inf: no power law through it)
            if lo is not None and lo[1] > 0 and math.isfinite(hi[1]):
                p = math.log(hi[1] / lo[1]) / math.log(hi[0] / lo[0])
                dt = lo[0] * (target / lo[1]) ** (1.0 / p) if p > 0 else None
            elif lo is None and math.isfinite(hi[1]):
                p = (
                    math.log(his[-1][1] / his[-2][1]) / math.log(his[-1][0] / his[-2][0])
                    if len(his) > 1 and math.isfinite(his[-2][1])
                    else 1.0
                )
                dt = hi[0] * (target / hi[1]) ** (1.0 / p) if p > 0 else None
            low = lo[0] if lo is not None else 0.0
            if dt is None or not (low < dt < hi[0]) or not math.isfinite(dt):
                dt = math.sqrt(low * hi[0]) if low > 0 else 0.125 * hi[0]
        m, *out = trial(dt)
        if m <= bound:
            if m >= STEP_FILL * bound:
                return (dt, *out)
            lo, best = (dt, m), (dt, *out)
        else:
            hi = (dt, m)
            his.append(hi)
        dt = None
    if lo is not None:
        return best
    raise RuntimeError(  # every trial settled more than the bound, or beyond the law's forces
        f"at day {row['day']:g}, no step of the days settles at most max_increment = {bound:g} m "
        f"within the forces the law takes: even {hi[0]:.3g} days give {hi[1]:.3g} m; the traffic "
        "(trains a day, axles) or the law's parameters are far beyond their range"
    )


def force_change(predicted, new, where) -> float:
    """The largest departure of the peak support forces ``new`` from those the step
    ``predicted`` (the explicit step's: its start's) over the sleepers ``where``, relative to
    the force predicted at the sleeper, or to the traffic type's mean predicted peak there
    where that is larger: every law's settlement grows as a power of the force, so that a
    relative error of the force is what makes a relative error of the settlement (an impact of
    300 kN next to a mean of 50 kN is held to the same 10 % as the mean). Left out are the
    sleepers that no wheel reaches before or after (a peak below UNREACHED x that mean): a
    hanging sleeper whose void is about as deep as the rail's deflection under a wheel is
    reached or not, a threshold no shorter step resolves (its force jumps between 0 and some
    20-30 kN), and its settlement stops while no wheel reaches it."""
    mean = np.mean(predicted[:, where], axis=1, keepdims=True)
    reached = (predicted >= UNREACHED * mean) & (new >= UNREACHED * mean)
    change = np.where(reached, np.abs(new - predicted), 0.0) / np.maximum(predicted, mean)
    return float(np.max(change[:, where]))
