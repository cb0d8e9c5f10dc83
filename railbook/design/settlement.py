"""Settlement laws of ballast track and subgrade, as objects with their sources.

Four laws, each a frozen dataclass holding its parameters, its ``source`` (full reference)
and a ``verified`` text (what was and what could not be checked against the primary source):

- :class:`Varandas` (Varandas, Hölscher & Silva 2014): ballast, with a load-histogram memory;
- :class:`LiSelig` (Li & Selig 1996): cumulative plastic strain of a fine-grained subgrade,
  integrated over the subgrade's depth;
- :class:`Sato` (Sato 1995): y = gamma (1 - exp(-alpha N)) + beta N;
- :class:`Shenton` (Shenton 1985): S = K1 N^0.2 + K2 N.

Build them with :func:`varandas`, :func:`li_selig`, :func:`sato`, :func:`shenton` (every
argument is checked first; the defaults, each with unit and source, are read from
``data/settlement/laws.toml``) and apply them with :func:`accumulate`::

    law = varandas()
    s = accumulate(law, peak_force, cycles)   # peak_force [N] (traffic, sleeper) -> s [m] (sleeper)

Every law also has a stateful incremental interface, for a closed loop in which the
settlement feeds back into the dynamics step by step (the state passed in is not changed)::

    state = law.initial_state(n_sleepers)
    ds, state = law.increment(state, forces, cycles)  # forces [N] (traffic, sleeper), cycles (traffic,)

A step's cycles of several traffic types count as evenly interleaved, so that one step
equals two steps of the same traffic mix with the cycles split between them (to round-off).
:func:`accumulate` is the sum of such increments, one per day (or per step of days).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .settlement_inputs import (
    _defaults,
    _filled,
    _float_array,
    _number,
    _refuse,
    _refuse_at,
    _shown,
    _step_inputs,
    _whole,
)

__all__ = ["LiSelig", "Sato", "Shenton", "Varandas", "accumulate", "li_selig", "sato", "shenton", "varandas"]

#: the largest exponents alpha and beta of Varandas's law (0.6 and 0.82 by default; the cost of
#: its power sums grows with beta)
MAX_EXPONENT = 10.0
#: the most load levels (Varandas) and sublayers (Li & Selig) of a law (300 and 40 by default;
#: the state holds levels x sleepers numbers)
MAX_LEVELS = 100_000


# ---------------------------------------------------------------------------------------------
# sums of n^-beta


_BERNOULLI = (1 / 6, -1 / 30, 1 / 42, -1 / 30, 5 / 66, -691 / 2730, 7 / 6)  # B_2 ... B_14


def _power_sum(lo, hi, beta):
    """sum_{k = lo+1}^{hi} k^(-beta) [-] for real 0 <= lo <= hi (arrays) and beta > 0.

    It is zeta(beta, lo + 1) - zeta(beta, hi + 1), the Hurwitz zeta function continued
    analytically (its series diverges for beta <= 1; the difference does not; for beta = 1,
    -digamma takes its place), so non-whole counts interpolate smoothly. Arguments q below
    16 + 2 ceil(beta) are shifted up with zeta(beta, q) = q^-beta + zeta(beta, q + 1); above,
    the Euler-Maclaurin expansion zeta(beta, q) = q^(1-beta)/(beta-1) + q^-beta/2
    + sum_{k=1}^{7} B_2k/(2k)! (beta)_(2k-1) q^(-beta-2k+1) is used (its first omitted term
    is below 1e-18 of q^-beta there); the two leading terms of the difference are written with
    expm1/log1p, so that a few cycles after very many keep their full relative precision.
    """
    s = float(beta)
    q1 = np.asarray(lo, dtype=float) + 1.0
    q2 = np.asarray(hi, dtype=float) + 1.0
    q1, q2 = (np.array(q) for q in np.broadcast_arrays(q1, q2))
    out = np.zeros(q1.shape)
    shift = 16.0 + 2.0 * math.ceil(s)
    # the shifts, on the arguments below ``shift`` only (a few new load levels among
    # thousands): every other one would add exact zeros
    low = np.flatnonzero((q1 < shift) | (q2 < shift))
    if len(low):
        a, b, acc = q1.flat[low], q2.flat[low], out.flat[low]
        while True:
            m1, m2 = a < shift, b < shift
            if not (m1.any() or m2.any()):
                break
            acc += np.where(m1, a, 1.0) ** -s * m1 - np.where(m2, b, 1.0) ** -s * m2
            a += m1
            b += m2
        q1.flat[low], q2.flat[low], out.flat[low] = a, b, acc
    log_ratio = np.log1p((q2 - q1) / q1)
    if s == 1.0:
        out += log_ratio
    else:
        out += q1 ** (1.0 - s) * np.expm1((1.0 - s) * log_ratio) / (1.0 - s)
    out -= q1**-s * np.expm1(-s * log_ratio) / 2.0
    for k, b2k in enumerate(_BERNOULLI, start=1):
        n = 2 * k - 1
        coef = b2k / math.factorial(2 * k) * math.prod(s + i for i in range(n))
        out += coef * (q1 ** (-s - n) - q2 ** (-s - n))
    return out


def _pow_diff(x, dx, p):
    """(x + dx)^p - x^p for x, dx >= 0, accurate when dx << x."""
    x, dx = np.broadcast_arrays(np.asarray(x, float), np.asarray(dx, float))
    ratio = np.divide(dx, x, out=np.zeros(x.shape), where=x > 0)
    grown = np.power(x, p, out=np.zeros(x.shape), where=x > 0) * np.expm1(p * np.log1p(ratio))
    return np.where(x > 0, grown, np.power(dx, p))


# ---------------------------------------------------------------------------------------------
# the laws


class _Law:
    """What the four laws share: the state's check and :meth:`increment`."""

    _state_keys: ClassVar[tuple] = ()

    def _state_shapes(self, n_sleepers) -> dict:  # pragma: no cover - each law has its own
        raise NotImplementedError

    def initial_state(self, n_sleepers) -> dict:
        """The memory of the law before any traffic: {name: zeros} (numpy arrays).

        Parameters
        ----------
        n_sleepers : int  [-]  the number of sleepers (support points)

        Returns
        -------
        dict of numpy.ndarray
        """
        n = _whole("n_sleepers", n_sleepers, lo=1)
        return {k: np.zeros(shape) for k, shape in self._state_shapes(n).items()}

    def _n_sleepers(self, state) -> int:
        if not isinstance(state, dict) or set(state) != set(self._state_keys):
            _refuse("state", state, f"a dict with the keys {self._state_keys} (from initial_state())")
        n = np.shape(state[self._state_keys[0]])[-1] if np.ndim(state[self._state_keys[0]]) else 0
        for k, shape in self._state_shapes(n).items():
            if np.shape(state[k]) != shape:
                _refuse("state", f"<{k} of shape {np.shape(state[k])}>", f"{k} of shape {shape}")
            a = _float_array(f"state[{k!r}]", state[k])
            if not np.all(np.isfinite(a) & (a >= 0)):  # cycles counted: finite, never negative
                _refuse(f"state[{k!r}]", "<an array with negative or non-finite entries>", "counts >= 0")
        return n

    def _finite(self, ds):
        """``ds`` if every increment is finite, else ValueError naming the law (its parameters
        overflow under these forces and cycles)."""
        bad = ~np.isfinite(ds)
        if bad.any():
            j = int(np.argmax(bad))
            raise ValueError(
                f"the law {self!r} gives the settlement increment {float(ds[j])!r} at sleeper {j} (and "
                f"{int(bad.sum()) - 1} more): its parameters overflow under these forces and cycles"
            )
        return ds

    def _check_forces(self, forces, name, labels):
        """Law-specific limits on the forces (none by default)."""

    def increment(self, state, forces, cycles):
        """The settlement of one step and the state after it.

        Parameters
        ----------
        state : dict  the memory before the step (from :meth:`initial_state` or the last call);
            it is not changed
        forces : array (n_traffic, n_sleepers)  [N]  the peak support force of one axle passage
            of each traffic type at each sleeper
        cycles : array (n_traffic,)  [-]  the axle passes of each traffic type in the step
            (any real number >= 0; the cycles of a step count as evenly interleaved)

        Returns
        -------
        ds : numpy.ndarray (n_sleepers,)  [m]  the settlement of the step
        state : dict  the memory after the step
        """
        return self._checked_step(state, forces, cycles, self._n_sleepers(state))

    def _checked_step(self, state, forces, cycles, n, labels=None):
        """:meth:`increment` of a state taken as valid (``n`` sleepers): the forces and cycles
        checked, a refusal naming the entry by ``labels`` ({"traffic": names or None,
        "sleeper": numbers or None}; default: their indices), the increments finite."""
        labels = labels or {"traffic": None, "sleeper": None}
        f, c = _step_inputs(forces, cycles, n, labels=labels)
        self._check_forces(f, "forces", labels)
        ds, after = self._step(state, f, c)
        return self._finite(ds), after


@dataclass(frozen=True)
class Varandas(_Law):
    r"""Ballast settlement with load-histogram memory, Varandas, Hölscher & Silva (2014).

    The settlement increment of one load cycle of amplitude :math:`\bar F` is

    .. math:: \Delta S = \frac{\gamma}{\zeta} \int_0^{\bar F}
              \frac{\mathrm d}{\mathrm df}\left(\frac{f}{F_0}\right)^{\alpha+1} h(f)^{-\beta}\,\mathrm df,
              \qquad \zeta = \sum_{n=1}^{N_0} n^{-\beta},

    with :math:`h(f)` the number of cycles so far (this one included) of amplitude :math:`\ge f`.
    Written with :math:`u(f) = (f/F_0)^{\alpha+1}` and :math:`H(N) = \sum_{n\le N} n^{-\beta}`,
    the counts at a level :math:`f` run through 1, 2, ..., :math:`h(f)` whatever the order of
    the cycles, so the settlement after any set of cycles is
    :math:`S = (\gamma/\zeta) \int_0^\infty H(h(f))\,\mathrm du(f)`: it depends only on the final
    histogram. Under a constant amplitude :math:`F`, :math:`S_N = \gamma (F/F_0)^{\alpha+1} H(N)/H(N_0)`,
    so :math:`F_0` repeated :math:`N_0` times gives :math:`\gamma`.

    Two levels, :math:`N_1` cycles of :math:`F_1` and :math:`N_2` of :math:`F_2 < F_1`: for
    :math:`f \le F_2`, :math:`h = N_1 + N_2`; for :math:`F_2 < f \le F_1`, :math:`h = N_1`. Hence,
    with :math:`u_i = u(F_i)`,

    - heavy first: :math:`S = (\gamma/\zeta)[u_1 H(N_1) + u_2 (H(N_1 + N_2) - H(N_1))]`, the light
      cycles settling by :math:`u_2 (H(N_1+N_2) - H(N_1)) < u_2 H(N_2)`, less than on a fresh
      track: the heavy loads' memory reduces the settlement of later lighter ones;
    - light first: :math:`S = (\gamma/\zeta)[u_2 H(N_2) + u_2 (H(N_1+N_2) - H(N_2)) + (u_1 - u_2) H(N_1)]`;

    both equal :math:`(\gamma/\zeta)[(u_1 - u_2) H(N_1) + u_2 H(N_1 + N_2)]`, after different
    intermediate values.

    Discretisation: load levels :math:`f_j = j\,F_{max}/L`, :math:`j = 0..L`; the state counts,
    for each interval :math:`(f_{j-1}, f_j]`, the cycles whose amplitude exceeds
    :math:`f_{j-1}`; a cycle of amplitude :math:`F` adds :math:`\Delta u_j = u(\min(F, f_j)) -
    u(f_{j-1})` times the interval's count to the power :math:`-\beta`. This is exact whenever
    every amplitude lies on a level, and for any constant amplitude; otherwise an amplitude
    inside an interval is remembered as reaching its top, an error below one level spacing
    that falls as the levels are refined. :math:`n` cycles at once add
    :math:`\Delta u_j [H(h_j + n) - H(h_j)]` exactly (:func:`_power_sum`); a step's cycles of
    several amplitudes each get the mean weight :math:`[H(h_j + r_j) - H(h_j)]/r_j` of the
    :math:`r_j` cycles the interval counts in the step (exact on levels, where the order does
    not matter).

    Parameters
    ----------
    alpha : float  [-]  amplitude exponent: the settlement grows with (F/F0)^(alpha+1)
    beta : float  [-]  memory exponent: the n-th cycle at a level weighs n^-beta
    gamma : float  [m]  settlement after N0 cycles of F0
    N0 : float  [-]  reference number of cycles
    F0 : float  [N]  reference load amplitude
    levels : int  [-]  number of load levels of the discretisation
    max_force : float  [N]  the top load level; larger forces are refused
    """

    alpha: float
    beta: float
    gamma: float
    N0: float
    F0: float
    levels: int
    max_force: float

    source: ClassVar[str] = (
        "Varandas, J.N., Hölscher, P., Silva, M.A.G. (2014). Settlement of ballasted track under "
        "traffic loading: application to transition zones. Proceedings of the Institution of Mechanical "
        "Engineers, Part F: Journal of Rail and Rapid Transit 228(3), 242-259, doi:10.1177/0954409712471610; "
        "defaults as implemented in Deltares' ROSE (github.com/PlatypusBytes/ROSE, "
        "rose/model/accumulation_model.py, class Varandas)"
    )
    verified: ClassVar[str] = (
        "Checked against ROSE's code (a secondary source): the defaults alpha 0.6, beta 0.82, gamma 10 mm, "
        "N0 1e6, F0 50 kN, and the increment gamma/M int_0^F f^alpha (h(f)+1)^-beta df with "
        "M = F0^(alpha+1)/(alpha+1) sum n^-beta, its h the earlier cycles (so its h + 1 is this h). "
        "Differences from ROSE: its M sums n = 1..N0-1 (range(1, N0)), here n = 1..N0 as its docstring "
        "writes, so that F0 N0 times gives gamma exactly; ROSE keeps one counter per node and integrates "
        "up to the largest force of all trains (trapezoid, 100 points), here a count per load level and "
        "the integral up to the cycle's own amplitude, as the formula reads. Not checked: the paper "
        "itself could not be read here (its equations, whether h includes the current cycle, where the "
        "defaults come from)."
    )
    _state_keys: ClassVar[tuple] = ("counts",)

    def __post_init__(self):
        set_ = functools.partial(object.__setattr__, self)
        # (exponents beyond 10: a power of the load level far beyond any ballast's, and the
        # power sums' cost grows with beta)
        set_("alpha", _number("alpha", self.alpha, hi=MAX_EXPONENT))
        set_("beta", _number("beta", self.beta, hi=MAX_EXPONENT))
        set_("gamma", _number("gamma", self.gamma, "m"))
        set_("N0", float(_whole("N0", self.N0)))
        set_("F0", _number("F0", self.F0, "N"))
        set_("levels", _whole("levels", self.levels, hi=MAX_LEVELS))
        set_("max_force", _number("max_force", self.max_force, "N"))

    @functools.cached_property
    def _edges(self):
        """(u at the lower edges, the edges [N], u at the upper edges), u = (f/F0)^(alpha+1)."""
        f = np.linspace(0.0, self.max_force, self.levels + 1)
        return f[:-1, None], f[1:, None], (f[:-1, None] / self.F0) ** (self.alpha + 1)

    @functools.cached_property
    def _scale(self):
        """gamma / zeta [m], zeta = sum_{n<=N0} n^-beta."""
        return self.gamma / float(_power_sum(0.0, self.N0, self.beta))

    def _state_shapes(self, n):
        return {"counts": (self.levels, n)}

    def _check_forces(self, forces, name, labels):
        _refuse_at(
            name,
            forces,
            forces > self.max_force,
            labels,
            f"<= max_force = {self.max_force:g} of the law",
            "N",
        )

    def _step(self, state, forces, cycles):
        counts = np.asarray(state["counts"], dtype=float)
        lower, upper, u_lower = self._edges
        r = np.zeros(counts.shape)  # cycles counted at each level in the step
        w = np.zeros(counts.shape)  # sum of their Delta u
        for f, n in zip(forces, cycles):
            if n == 0:
                continue
            touched = f[None, :] > lower
            # Delta u of the levels the force reaches (the others add exact zeros): the
            # powers of those only, a third of the 300 levels under a 100 kN peak
            du = np.zeros(counts.shape)
            level, sleeper = np.nonzero(touched)
            du[level, sleeper] = (np.minimum(f[sleeper], upper[level, 0]) / self.F0) ** (
                self.alpha + 1
            ) - u_lower[level, 0]
            w += n * du
            r += n * touched
        weight, t = np.zeros(r.shape), r > 0  # (only the levels the step touches: the rest weigh 0)
        weight[t] = _power_sum(counts[t], counts[t] + r[t], self.beta) / r[t]
        return self._scale * np.sum(w * weight, axis=0), {"counts": counts + r}


@dataclass(frozen=True)
class LiSelig(_Law):
    r"""Cumulative plastic strain of a fine-grained subgrade, Li & Selig (1996), over its depth.

    .. math:: \varepsilon_p = a \left(\frac{\sigma_d}{\sigma_s}\right)^m N^b \quad [\%], \qquad
              S = \int_{d}^{d+t} \frac{\varepsilon_p(z)}{100}\,\mathrm dz

    with :math:`\sigma_d(z)` the deviator stress of one axle passage at depth :math:`z` below the
    sleeper base, :math:`\sigma_s` the soil's compressive strength and :math:`a, b, m` the
    parameters of its soil class (CH, CL, MH, ML). :math:`\sigma_d` is taken as the vertical
    stress of the support force :math:`F` spread by the 2:1 rule (the approximate textbook method:
    the load spreads one horizontal to two vertical, e.g. Holtz & Kovacs 1981, An Introduction
    to Geotechnical Engineering, Prentice-Hall), :math:`\sigma_d = F/((B + z)(L + z))`, over the
    support area :math:`B \times L` of the (half) sleeper; the integral is the midpoint rule over
    ``sublayers`` equal sublayers.

    Several load levels combine by the strain-hardening (equivalent-cycles) rule: the strain
    reached carries over to a new stress level as the number of cycles that gives that strain
    there. For this power law the rule is commutative: each sublayer keeps
    :math:`X = \sum_k (\sigma_{d,k}/\sigma_s)^{m/b} N_k` and :math:`\varepsilon_p = a X^b`. Under a
    constant load it is the formula above. The law is meant for stress ratios below failure,
    :math:`\sigma_d < \sigma_s`; that is not enforced.

    Parameters
    ----------
    soil : str  [-]  soil class (CH, CL, MH, ML), a label once a, b, m are given
    a : float  [-]  strain coefficient [%]
    b : float  [-]  cycle exponent
    m : float  [-]  stress exponent
    compressive_strength : float  [Pa]  the soil's compressive strength sigma_s
    depth : float  [m]  depth of the subgrade's top below the sleeper base (ballast + sub-ballast)
    thickness : float  [m]  thickness of the subgrade layer integrated over
    sublayers : int  [-]  number of sublayers of the depth integral
    support_width : float  [m]  width B of the sleeper's support area
    support_length : float  [m]  length L of the support area under one rail seat
    """

    soil: str
    a: float
    b: float
    m: float
    compressive_strength: float
    depth: float
    thickness: float
    sublayers: int
    support_width: float
    support_length: float

    source: ClassVar[str] = (
        "Li, D., Selig, E.T. (1996). Cumulative plastic deformation for fine-grained subgrade soils. "
        "Journal of Geotechnical Engineering 122(12), 1006-1013, "
        "doi:10.1061/(ASCE)0733-9410(1996)122:12(1006)"
    )
    verified: ClassVar[str] = (
        "Not checked against the paper (it could not be read here). The formula and the soil-class values "
        "(ML a 0.64 b 0.10 m 1.7, MH 0.84 0.13 2.0, CL 1.1 0.16 2.0, CH 1.2 0.18 2.4) are taken from a "
        "secondary source, Deltares' ROSE (rose/model/accumulation_model.py, class LiSelig), which cites the "
        "paper. The strain in percent is inferred (with these a, strains as fractions would exceed 100 %), "
        "not verified. Assumed, not from the paper: sigma_d = the vertical stress of the 2:1 rule, the "
        "strain-hardening rule for several load levels (the standard equivalent-cycles procedure; its use "
        "with this law is not verified here), and every default of depth, thickness, support area and "
        "compressive strength."
    )
    _state_keys: ClassVar[tuple] = ("equivalent_cycles",)

    def __post_init__(self):
        classes = tuple(_defaults()["li_selig"]["classes"])
        if not isinstance(self.soil, str) or self.soil not in classes:
            _refuse("soil", self.soil, f"one of {', '.join(classes)}")
        set_ = functools.partial(object.__setattr__, self)
        set_("a", _number("a", self.a))
        set_("b", _number("b", self.b))
        set_("m", _number("m", self.m))
        set_("compressive_strength", _number("compressive_strength", self.compressive_strength, "Pa"))
        set_("depth", _number("depth", self.depth, "m", lo_open=False))
        set_("thickness", _number("thickness", self.thickness, "m"))
        set_("sublayers", _whole("sublayers", self.sublayers, hi=MAX_LEVELS))
        set_("support_width", _number("support_width", self.support_width, "m"))
        set_("support_length", _number("support_length", self.support_length, "m"))

    @property
    def support_area(self) -> float:
        """B L [m^2]"""
        return self.support_width * self.support_length

    @functools.cached_property
    def _spread_area(self):
        """(B + z)(L + z) [m^2] at the sublayers' midpoints z."""
        dz = self.thickness / self.sublayers
        z = self.depth + dz * (np.arange(self.sublayers) + 0.5)
        return ((self.support_width + z) * (self.support_length + z))[:, None]

    def _state_shapes(self, n):
        return {"equivalent_cycles": (self.sublayers, n)}

    def _step(self, state, forces, cycles):
        x = np.asarray(state["equivalent_cycles"], dtype=float)
        dx = np.zeros(x.shape)
        for f, n in zip(forces, cycles):
            if n:
                dx += n * (f[None, :] / self._spread_area / self.compressive_strength) ** (self.m / self.b)
        dz = self.thickness / self.sublayers
        ds = dz * self.a / 100.0 * np.sum(_pow_diff(x, dx, self.b), axis=0)
        return ds, {"equivalent_cycles": x + dx}


class _CountLaw(_Law):
    """Laws S = g(F) Y(N), g = (F/F_ref)^n, several loads combined by time hardening."""

    _state_keys: ClassVar[tuple] = ("cycles",)

    def _state_shapes(self, n):
        return {"cycles": (n,)}

    def _step(self, state, forces, cycles):
        count = np.asarray(state["cycles"], dtype=float)
        total = float(np.sum(cycles))
        if total == 0:
            return np.zeros(count.shape), {"cycles": count.copy()}
        factor = np.where(
            forces > 0, (forces / self.reference_force) ** self.load_exponent, 0.0
        )  # no load: 0
        g = np.sum(cycles[:, None] * factor, axis=0) / total
        return g * self._grow(count, total), {"cycles": count + total}


@dataclass(frozen=True)
class Sato(_CountLaw):
    r"""Ballast settlement y = gamma (1 - exp(-alpha N)) + beta N, Sato (1995), scaled by the load.

    .. math:: y = \left(\frac{F}{F_{ref}}\right)^{n} \left[\gamma\,(1 - e^{-\alpha N}) + \beta N\right]

    :math:`N` the axle passes, :math:`\gamma` the initial (consolidation) settlement reached with
    rate :math:`\alpha`, :math:`\beta` the settlement per cycle of the later, linear phase, and the
    load factor :math:`(F/F_{ref})^n` an assumption (flagged: Sato's dependence of the terms on
    the load could not be checked; n = 1, settlement proportional to the support force,
    is the default).

    Several load levels combine by time hardening: the shape in :math:`N` advances with the
    count of all axle passes, each pass settling at the rate of its own load factor, so a step of
    :math:`n_k` passes of each load :math:`F_k` from count :math:`N` adds
    :math:`\bar g\,[Y(N + \sum n_k) - Y(N)]`, :math:`\bar g = \sum_k n_k g(F_k) / \sum_k n_k`.

    Parameters
    ----------
    gamma : float  [m]  initial settlement reached in the first phase
    alpha : float  [-]  rate of the first phase, per axle pass
    beta : float  [m]  settlement per axle pass of the linear phase
    reference_force : float  [N]  F_ref, the support force at which the parameters hold
    load_exponent : float  [-]  n, the exponent of the load factor (F/F_ref)^n
    """

    gamma: float
    alpha: float
    beta: float
    reference_force: float
    load_exponent: float

    source: ClassVar[str] = (
        "Sato, Y. (1995). Japanese studies on deterioration of ballasted track. Vehicle System Dynamics "
        "24(sup1), 197-208, doi:10.1080/00423119508969625"
    )
    verified: ClassVar[str] = (
        "Not checked against the paper (it could not be read here): the form y = gamma (1 - exp(-alpha N)) "
        "+ beta N is the one the secondary literature quotes for Sato; the pages and DOI are not verified; "
        "the load factor (F/F_ref)^n, the time-hardening rule for several loads and every default "
        "parameter are assumptions (illustrative values, not Sato's)."
    )

    def __post_init__(self):
        set_ = functools.partial(object.__setattr__, self)
        set_("gamma", _number("gamma", self.gamma, "m", lo_open=False))
        set_("alpha", _number("alpha", self.alpha))
        set_("beta", _number("beta", self.beta, "m", lo_open=False))
        set_("reference_force", _number("reference_force", self.reference_force, "N"))
        set_("load_exponent", _number("load_exponent", self.load_exponent, lo_open=False))

    def _grow(self, count, n):
        """Y(N + n) - Y(N) [m]"""
        return self.gamma * np.exp(-self.alpha * count) * -np.expm1(-self.alpha * n) + self.beta * n


@dataclass(frozen=True)
class Shenton(_CountLaw):
    r"""Ballast settlement S = K1 N^0.2 + K2 N, Shenton (1985), scaled by the load.

    .. math:: S = \left(\frac{F}{F_{ref}}\right)^{n} \left[K_1 N^{p} + K_2 N\right], \qquad p = 0.2

    :math:`N` the axle passes; the load factor :math:`(F/F_{ref})^n` (default n = 1: settlement
    proportional to the load, as Shenton's equivalent-axle-load factor is quoted in the
    secondary literature) is flagged as not verified. Several load levels combine by time
    hardening, as in :class:`Sato`.

    Parameters
    ----------
    K1 : float  [m]  coefficient of the N^p term
    K2 : float  [m]  settlement per axle pass of the linear term
    power : float  [-]  p, Shenton's 0.2
    reference_force : float  [N]  F_ref, the support force at which K1, K2 hold
    load_exponent : float  [-]  n, the exponent of the load factor (F/F_ref)^n
    """

    K1: float
    K2: float
    power: float
    reference_force: float
    load_exponent: float

    source: ClassVar[str] = (
        "Shenton, M.J. (1985). Ballast deformation and track deterioration. In: Track Technology, "
        "Proceedings of a conference organized by the Institution of Civil Engineers, University of "
        "Nottingham, 11-13 July 1984. Thomas Telford, London, doi:10.1680/tt.02289 (the book)"
    )
    verified: ClassVar[str] = (
        "Not checked against the paper (it could not be read here): S = K1 N^0.2 + K2 N is the form the "
        "secondary literature quotes; the load dependence (linear in an equivalent axle load, as recalled "
        "from reviews) is not verified and is written as the load factor (F/F_ref)^n; the time-hardening "
        "rule for several loads and every default K1, K2 are assumptions (illustrative values)."
    )

    def __post_init__(self):
        set_ = functools.partial(object.__setattr__, self)
        set_("K1", _number("K1", self.K1, "m", lo_open=False))
        set_("K2", _number("K2", self.K2, "m", lo_open=False))
        set_("power", _number("power", self.power, hi=1.0))
        set_("reference_force", _number("reference_force", self.reference_force, "N"))
        set_("load_exponent", _number("load_exponent", self.load_exponent, lo_open=False))

    def _grow(self, count, n):
        """Y(N + n) - Y(N) [m]"""
        return self.K1 * _pow_diff(count, n, self.power) + self.K2 * n


# ---------------------------------------------------------------------------------------------
# factories (defaults from data/settlement/laws.toml)


def varandas(alpha=None, beta=None, gamma=None, N0=None, F0=None, levels=None, max_force=None) -> Varandas:
    """The Varandas et al. (2014) law; every argument left out (None) from laws.toml.

    Parameters
    ----------
    alpha : float  [-]  amplitude exponent (default 0.6)
    beta : float  [-]  memory exponent (default 0.82)
    gamma : float  [m]  settlement after N0 cycles of F0 (default 0.01)
    N0 : float  [-]  reference number of cycles, a whole number (default 1e6)
    F0 : float  [N]  reference load amplitude (default 50e3)
    levels : int  [-]  number of load levels (default 300)
    max_force : float  [N]  the top load level (default 300e3)

    Returns
    -------
    Varandas
    """
    given = {"alpha": alpha, "beta": beta, "gamma": gamma, "N0": N0, "F0": F0, "levels": levels}
    return Varandas(**_filled("varandas", {**given, "max_force": max_force}))


def li_selig(
    soil=None,
    a=None,
    b=None,
    m=None,
    compressive_strength=None,
    depth=None,
    thickness=None,
    sublayers=None,
    support_width=None,
    support_length=None,
) -> LiSelig:
    """The Li & Selig (1996) law over a subgrade layer; every argument left out from laws.toml.

    a, b, m default to the values of the soil class.

    Parameters
    ----------
    soil : str  [-]  CH, CL, MH or ML (default CL)
    a, b, m : float  [-]  the law's parameters (default: the soil class's)
    compressive_strength : float  [Pa]  sigma_s (default 100e3)
    depth : float  [m]  depth of the subgrade's top below the sleeper base (default 0.5)
    thickness : float  [m]  thickness of the subgrade layer (default 2.0)
    sublayers : int  [-]  sublayers of the depth integral (default 40)
    support_width, support_length : float  [m]  the support area B x L (default 0.26 x 0.9)

    Returns
    -------
    LiSelig
    """
    args = _filled(
        "li_selig",
        {
            "soil": soil,
            "compressive_strength": compressive_strength,
            "depth": depth,
            "thickness": thickness,
            "sublayers": sublayers,
            "support_width": support_width,
            "support_length": support_length,
        },
    )
    classes = _defaults()["li_selig"]["classes"]
    if not isinstance(args["soil"], str) or args["soil"] not in classes:
        _refuse("soil", args["soil"], f"one of {', '.join(classes)}")
    own = classes[args["soil"]]
    abm = {
        "a": own["a"] if a is None else a,
        "b": own["b"] if b is None else b,
        "m": own["m"] if m is None else m,
    }
    return LiSelig(**args, **abm)


def sato(gamma=None, alpha=None, beta=None, reference_force=None, load_exponent=None) -> Sato:
    """The Sato (1995) law; every argument left out from laws.toml (illustrative defaults).

    Parameters
    ----------
    gamma : float  [m]  initial settlement
    alpha : float  [-]  rate of the first phase, per axle pass
    beta : float  [m]  settlement per axle pass of the linear phase
    reference_force : float  [N]  F_ref
    load_exponent : float  [-]  n of the load factor (F/F_ref)^n

    Returns
    -------
    Sato
    """
    given = {"gamma": gamma, "alpha": alpha, "beta": beta, "reference_force": reference_force}
    return Sato(**_filled("sato", {**given, "load_exponent": load_exponent}))


def shenton(K1=None, K2=None, power=None, reference_force=None, load_exponent=None) -> Shenton:
    """The Shenton (1985) law; every argument left out from laws.toml (illustrative defaults).

    Parameters
    ----------
    K1 : float  [m]  coefficient of the N^0.2 term
    K2 : float  [m]  settlement per axle pass of the linear term
    power : float  [-]  the exponent 0.2
    reference_force : float  [N]  F_ref
    load_exponent : float  [-]  n of the load factor (F/F_ref)^n

    Returns
    -------
    Shenton
    """
    given = {"K1": K1, "K2": K2, "power": power, "reference_force": reference_force}
    return Shenton(**_filled("shenton", {**given, "load_exponent": load_exponent}))


# ---------------------------------------------------------------------------------------------


def _labels(da, dim):
    return da[dim].values if dim in da.coords else None


def accumulate(law, peak_force, cycles):
    """The settlement of each sleeper under traffic.

    Parameters
    ----------
    law : Varandas, LiSelig, Sato or Shenton
    peak_force : xarray.DataArray (traffic, sleeper)  [N]  the largest support force of one axle
        passage of each traffic type at each sleeper (finite, >= 0)
    cycles : number, 1-D array over traffic, or xarray.DataArray (traffic) or (day, traffic)  [-]
        the axle passes of each traffic type: in total (a number counts for every type), or
        per day or step of days (dim ``day``); a type with zero cycles contributes nothing

    Returns
    -------
    xarray.DataArray (sleeper) or (day, sleeper)  [m]  the settlement, cumulative over the days
        when ``cycles`` has a day dim; the sum of :meth:`increment` steps, one per day
    """
    import xarray as xr

    if not isinstance(law, _Law):
        raise TypeError(
            f"law = {_shown(law)} is not a settlement law; make one with varandas(), li_selig(), ..."
        )
    if not isinstance(peak_force, xr.DataArray) or set(peak_force.dims) != {"traffic", "sleeper"}:
        dims = peak_force.dims if isinstance(peak_force, xr.DataArray) else type(peak_force).__name__
        _refuse("peak_force", f"<{dims}>", "an xarray.DataArray with the dims (traffic, sleeper)", "N")
    peak_force = peak_force.transpose("traffic", "sleeper")
    n_traffic, n_sleepers = peak_force.shape
    if not n_traffic or not n_sleepers:
        _refuse(
            "peak_force",
            f"<DataArray of shape {peak_force.shape}>",
            "one traffic type and one sleeper or more",
        )
    for name, a in (("peak_force", peak_force), ("cycles", cycles)):
        if isinstance(a, xr.DataArray) and "traffic" in a.coords:
            labels = a["traffic"].values.tolist()
            labels = labels if isinstance(labels, list) else [labels]
            if len(set(labels)) != len(labels):
                _refuse(name, f"<traffic {labels}>", "distinct traffic labels")

    day = None
    if isinstance(cycles, xr.DataArray) and cycles.ndim > 0:
        if cycles.dims not in (("traffic",), ("day", "traffic"), ("traffic", "day")):
            _refuse(
                "cycles",
                f"<DataArray {cycles.dims}>",
                "a DataArray with the dims (traffic) or (day, traffic)",
            )
        if "traffic" in cycles.coords and "traffic" in peak_force.coords:
            have, need = set(cycles["traffic"].values.tolist()), set(peak_force["traffic"].values.tolist())
            missing, extra = sorted(need - have, key=str), sorted(have - need, key=str)
            if missing or extra:
                _refuse(
                    "cycles",
                    f"<traffic {cycles['traffic'].values.tolist()}>",
                    f"counts for {missing}"
                    if missing
                    else f"counts for peak_force's traffic types and no others ({extra} are none of them)",
                )
            cycles = cycles.sel(traffic=peak_force["traffic"].values)
        if "day" in cycles.dims:
            cycles = cycles.transpose("day", "traffic")
            day = cycles["day"] if "day" in cycles.coords else None
            per_day = _float_array("cycles", cycles.values)
        else:
            per_day = _float_array("cycles", cycles.values)[None, :]
    else:
        c = _float_array("cycles", cycles.values if isinstance(cycles, xr.DataArray) else cycles)
        if c.ndim > 1:
            _refuse(
                "cycles",
                f"<array of shape {c.shape}>",
                "a number, a 1-D array, or a DataArray (day, traffic)",
            )
        per_day = np.broadcast_to(c, (n_traffic,))[None, :] if c.ndim == 0 else c[None, :]
    if per_day.shape[1] != n_traffic:
        _refuse(
            "cycles", f"<array of shape {per_day.shape[1:]}>", f"one count per traffic type ({n_traffic})"
        )

    labels = {"traffic": _labels(peak_force, "traffic"), "sleeper": _labels(peak_force, "sleeper")}
    forces, _ = _step_inputs(
        peak_force.values, np.zeros(n_traffic), n_sleepers, ("peak_force", "cycles"), labels
    )
    law._check_forces(forces, "peak_force", labels)
    by_day = "day" in getattr(cycles, "dims", ())
    where = {"day": day.values if day is not None else None} if by_day else {}
    shown = per_day if by_day else per_day[0]
    bad = ~np.isfinite(shown) | (shown < 0)
    _refuse_at("cycles", shown, bad, {**where, "traffic": labels["traffic"]}, "a finite number >= 0")

    state = law.initial_state(n_sleepers)
    out = np.zeros((per_day.shape[0], n_sleepers))
    total = np.zeros(n_sleepers)
    for i, counts in enumerate(per_day):
        ds, state = law._step(state, forces, counts)
        total = total + law._finite(ds)
        out[i] = total
    coords = {k: v for k, v in peak_force.coords.items() if v.dims == ("sleeper",)}  # labels, positions
    attrs = {"units": "m", "long_name": "settlement", "law": type(law).__name__}
    if not by_day:
        return xr.DataArray(out[0], dims=("sleeper",), coords=coords, attrs=attrs)
    if day is not None:
        coords["day"] = day
    return xr.DataArray(out, dims=("day", "sleeper"), coords=coords, attrs=attrs)
