"""A track at rest under its own weight on settled, unilateral supports (for railbook.design.settle).

railbook's dynamic models carry no gravity: displacements are measured from the unloaded track
(docs/model.md). Settlement changes that: where the ballast (or the slab's platform) under a
sleeper has gone down by ``s_i`` more than under its neighbours, the rail and its neighbours
hold the sleeper up, and it hangs above its support. :class:`SettledTrack` finds that rest
state: the static equilibrium of the track's own weight (rail, pads, sleepers, slab: the
consistent load ``g M t``, ``t`` 1 on every vertical DOF and 0 on the rotations, so that its
sum is the track's weight) on supports that push but never pull, each one's surface lowered by
its settlement (and by the line's own voids, which railbook measures from the unloaded track):

    support i carries  k_i (Delta_i - level_i)  if Delta_i > level_i, else nothing,

``Delta_i`` the compression of its spring (top minus bottom DOF, positive down) and
``level_i`` how far its surface lies below the unloaded track. The supports in contact are
found by an active-set iteration, as railbook.integration's static start with voids finds
them: solve with the supports in contact as springs, release those that would pull, close
those that the solve pushes through their surface, until the set no longer changes (a set
that comes back flips only its worst violation, which ends any cycle). It gives, per support,
its static force (its share of the track's weight), its gap ``level_i - Delta_i > 0`` where it
hangs, and the rail's rest deflection, from which the rail's vertical profile change is read.
"""

from __future__ import annotations

import numpy as np

from ..base.defaults import FREE_RAIL, MAX_PROFILE_SPACING, RAMP_LENGTH
from ..irregularity import band_limits
from ..irregularity import irregularity as make_irregularity
from ..layout import layout
from ..line import GAP_MAX
from ..track import assemble

#: a rest gap below this is no void (the support stays bonded in the dynamics) [m]: a gap
#: the static load only just opens closes under any wheel, and each void costs the time loop
#: one contact unknown per step
GAP_TOL = 1e-6
#: most active-set iterations of one rest state
REST_ITERATIONS = 500
#: a support that has hung stays unilateral in the dynamics until its rest force is back to
#: this fraction of its share of the unsettled track's weight (:meth:`SettledTrack.voided`)
REBOND = 0.5
#: the void [m] of a support unilateral in the dynamics that rests on its support (closed
#: under any wheel at once; a void needs a gap > 0, railbook.line.Line.with_gaps)
VOID_MIN = 1e-9


class SettledTrack:
    """The rest state of a line's track under its own weight, for any settlement of its supports.

    Parameters
    ----------
    line : railbook.line.Line
    elements_per_bay : int
    gravity : float  [m/s^2]
    """

    def __init__(self, line, elements_per_bay: int, gravity: float):
        n = line.n_supports
        hung = line.with_gaps(np.full(n, 1e-3))  # every support out of K: each is unilateral here
        tm = assemble(hung, elements_per_bay)
        t = np.zeros(tm.n_dof)  # 1 on every vertical DOF: a rigid translation down
        t[tm.node_w_dof] = 1.0
        t[tm.node_w_dof[layout(hung, elements_per_bay).in_slab()] + 2] = 1.0
        t[tm.support_top] = 1.0
        t[tm.support_bottom[tm.support_bottom >= 0]] = 1.0
        self.line, self.tm, self.gravity = line, tm, float(gravity)
        self.load = self.gravity * (tm.M @ t)
        self.mass = float(t @ (tm.M @ t))  # [kg] of the track (one rail)
        self.top, self.bot, self.k = tm.support_top, tm.support_bottom, tm.support_stiffness
        self.offset = line.gap()  # the line's own voids: its surfaces' levels before any traffic
        self._factor = (None, None)
        self.reference = self.rest(np.zeros(n))
        self.share = self.rest(-self.offset)["force"]  # [N] of the unsettled track, no void

    def _factorised(self, closed):
        """The banded Cholesky factor of the track on the supports ``closed`` (bool) as springs,
        kept for the last set asked for."""
        import scipy.sparse as sp

        from .. import banded

        key = closed.tobytes()
        if self._factor[0] != key:
            q = np.flatnonzero(closed)
            top, bot, k = self.top[q], self.bot[q], self.k[q]
            has = bot >= 0
            rows = np.concatenate([top, bot[has], top[has], bot[has]])
            cols = np.concatenate([top, bot[has], bot[has], top[has]])
            vals = np.concatenate([k, k[has], -k[has], -k[has]])
            extra = sp.csr_matrix((vals, (rows, cols)), shape=self.tm.K.shape)
            try:
                L = banded.cholesky(self.tm.K + extra, self.tm.bandwidth)
            except np.linalg.LinAlgError:
                raise RuntimeError(
                    f"the track's rest state on its settled supports has no equilibrium with only "
                    f"{len(q)} of its {len(closed)} supports in contact (the settlement leaves the rail "
                    "and sleepers hanging free): the settlement is out of the range this model is for"
                ) from None
            self._factor = (key, L)
        return self._factor[1]

    def _solve(self, closed, level):
        from .. import banded

        L = self._factorised(closed)
        rhs = self.load.copy()
        q = np.flatnonzero(closed)
        np.add.at(rhs, self.top[q], self.k[q] * level[q])
        has = q[self.bot[q] >= 0]
        np.add.at(rhs, self.bot[has], -self.k[has] * level[has])
        return banded.solve(L, rhs)

    def compression(self, u) -> np.ndarray:
        """[m] the compression of every support's spring (top minus bottom, positive down)."""
        return u[self.top] - np.where(self.bot >= 0, u[np.maximum(self.bot, 0)], 0.0)

    def rest(self, settlement, closed=None) -> dict:
        """The rest state with every support's surface lowered by ``settlement`` [m].

        Parameters
        ----------
        settlement : ndarray (n_supports,)  [m]
        closed : ndarray of bool, optional  a first guess of the supports in contact (default:
            all); the result does not depend on it

        Returns
        -------
        dict: ``u`` [m] the displacements, ``closed`` the supports in contact, ``force`` [N]
        each support's static force, ``gap`` [m] each one's gap (0 where it rests on its
        support), ``rail`` [m] the rail's deflection at every support
        """
        level = self.offset + np.asarray(settlement, float)
        closed = np.ones(len(level), bool) if closed is None else np.array(closed, bool)
        seen = set()
        for _ in range(REST_ITERATIONS):
            if not closed.any():
                closed[int(np.argmin(level))] = True
            u = self._solve(closed, level)
            delta = self.compression(u)
            now = delta > level
            if np.array_equal(now, closed):
                break
            if now.tobytes() in seen:  # a set seen before: flip only the worst violation
                worst = int(np.argmax(np.where(closed, level - delta, delta - level)))
                now = closed.copy()
                now[worst] = not now[worst]
            seen.add(now.tobytes())
            closed = now
        else:  # pragma: no cover - each flip is a strict improvement of a convex problem
            raise RuntimeError("the track's rest state on its settled supports did not settle")
        return {
            "u": u,
            "closed": closed,
            "force": np.where(closed, self.k * (delta - level), 0.0),
            "gap": np.where(closed, 0.0, level - delta),
            "rail": u[self.tm.pad_rail_dof],
        }

    def force_sensitivity(self, chunk=64) -> np.ndarray:
        """(n_supports, n_supports) [N/m] ``J[i, j] = dF_i / dlevel_j``: how the force of support
        ``i`` changes as the surface of support ``j`` is lowered, every support in contact (as
        under a wheel, whose load closes the small voids; linear, so the same whatever the
        loads). With ``C = B K^-1 B^T`` the compressions' flexibility (``B`` top minus bottom
        DOF), ``J = diag(k) (C diag(k) - I)``; a uniform lowering moves the track down without
        a force, ``J 1 = 0`` (to rounding; tested)."""
        from .. import banded

        top, bot, k = self.top, self.bot, self.k
        n, has = len(k), bot >= 0
        L = self._factorised(np.ones(n, bool))
        C = np.zeros((n, n))
        for j0 in range(0, n, chunk):  # K^-1 B^T a chunk of columns at a time
            j = np.arange(j0, min(n, j0 + chunk))
            bt = np.zeros((self.tm.n_dof, len(j)))
            bt[top[j], np.arange(len(j))] = 1.0
            hj = has[j]
            bt[bot[j][hj], np.flatnonzero(hj)] = -1.0
            x = banded.solve(L, bt)
            C[:, j] = x[top] - np.where(has[:, None], x[np.maximum(bot, 0)], 0.0)
        return k[:, None] * (C * k[None, :] - np.eye(n))

    def rail_at(self, u, x) -> np.ndarray:
        """[m] the rail's deflection at positions x [m] along the line (the elements' own
        shape functions: exact for the static loads at the nodes)."""
        e, Nw = self.tm.interpolation(np.clip(np.asarray(x, float), 0.0, self.line.length))
        return np.einsum("nk,nk->n", Nw, u[self.tm.elem_dofs[e]])

    def voided(self, rest, before=None) -> np.ndarray:
        """bool (n_supports,): the supports unilateral in the dynamics of the rest state ``rest``.

        A support with a rest gap of GAP_TOL or more hangs: unilateral. One that was unilateral
        ``before`` (the step before's) stays so until its rest force is back to REBOND x its
        share of the unsettled track's weight. Why: railbook's dynamics bond a support in
        contact at rest (it can pull), which is right while its preload exceeds any tension a
        passage puts on it and wrong for one that rests on its support with no preload, as a
        support next to hanging ones does: the slab's first support at a settled junction is
        held at the edge of lifting off by the rail, and its status flipping on the gap alone
        (1 um either way) changed the forces of its neighbours by 28 kN from one step to the
        next, a chatter that held the steps at 1/32 of the bound."""
        hang = rest["gap"] >= GAP_TOL
        if before is None:
            return hang
        return hang | (np.asarray(before, bool) & (rest["force"] < REBOND * self.share))

    def line_with(self, gap, voided=None):
        """The line with the supports ``voided`` (default: the gaps of GAP_TOL or more) as its
        voids, of their rest gaps (VOID_MIN where they rest on their support; above GAP_MAX:
        GAP_MAX, a support no wheel reaches), and how many were cut to GAP_MAX
        (:func:`clipped`)."""
        voided = gap >= GAP_TOL if voided is None else np.asarray(voided, bool)
        g = np.where(voided, np.clip(gap, VOID_MIN, GAP_MAX), 0.0)
        return self.line.with_gaps(g), clipped(gap)


def clipped(gap) -> int:
    """How many rest gaps [m] are deeper than GAP_MAX (cut to it in the dynamics)."""
    return int(np.sum(np.asarray(gap) > GAP_MAX))


def random_profile(line, band, seed, psd, std=None):
    """The random profile of a traffic type over a line (an xarray.DataArray over x [m], from
    before the line's start to beyond its end), or zeros for a smooth rail.

    The random part is the realisation ``railbook.irregularity(band, seed, psd)`` (the rail
    railbook.simulate runs over for that seed), sampled finely enough for the rail's settled
    shape too: at most an eighth of a sleeper spacing (and of the band's shortest wavelength);
    ``std`` [m] scales it to that standard deviation in its band (None: the PSD's own).
    """
    import xarray as xr

    fine = line.sleeper_spacing / 8.0
    if band == "smooth":  # zeros, checked as a measured profile is (no band)
        h = min(MAX_PROFILE_SPACING, fine)
        x = np.linspace(0.0, line.length, int(np.ceil(line.length / h)) + 1)
        return xr.DataArray(np.zeros(len(x)), dims="x", coords={"x": x}, attrs={"band": "smooth"})
    h = min(band_limits(band)[0] / 8.0, fine)
    length = 2.0 * np.ceil(line.length + 2.0)
    r = make_irregularity(band=band, seed=seed, psd=psd, length=length, dx=h, std=std)
    return r.sel(x=slice(-2.0 * h, line.length + 2.0 * h))


def fed_profile(random, rail_change, span: float):
    """The rail a traffic type runs over: its random profile plus the rail's settled profile
    change (positive down, a dip), less that change's mean where the train starts (over the
    wheels' start and the ramp, FREE_RAIL to FREE_RAIL + span + RAMP_LENGTH from the line's
    start): a uniform settlement is no irregularity, and the passage ramps its profile in.

    Parameters
    ----------
    random : xarray.DataArray (x)  [m]
    rail_change : ndarray  [m]  the settled profile change at random's x
    span : float  [m]  the simulated train's wheel span
    """
    x = random["x"].values
    start = (x >= FREE_RAIL) & (x <= FREE_RAIL + span + RAMP_LENGTH)
    ref = float(np.mean(rail_change[start])) if start.any() else 0.0
    return random.copy(data=random.values + rail_change - ref)
