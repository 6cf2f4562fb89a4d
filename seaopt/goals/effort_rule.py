"""The nominal-effort requirement as an exact bound on ``K_p`` (damping-rule mode).

Without a loop delay the nominal loop has ``P = P_n``, so its return difference is
``1 + P_n C`` and ``H_ru^n = (lambda + K_p) / (1 + P_n C)`` does not depend on ``w_c``
(with a delay ``T`` it does: the DOB no longer cancels, and the bound is not used). With
``K_d = fit(K_p)`` the requirement ``||H_ru^n||_inf <= u_max`` is therefore a
condition on ``K_p`` alone. Where the exact norm grows monotonically along the
rule (checked on a scan), its sub-level set is an interval ``K_p <= K_p^max(u_max)``
found by Brent's method on the exact metric (:func:`seaopt.loop.metrics.nominal_effort_db`,
the very function the exact check uses). The NLP then needs no effort samples at
all: the requirement becomes a box bound, exact instead of sampled, and a
change of ``u_max`` is a change of solver bounds, not a rebuild.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..loop.controller import Design
from ..loop.metrics import MetricGrid, nominal_effort_db
from ..loop.responses import LoopSpec

__all__ = ["EffortRule"]

#: points of the scan that decides monotonicity and brackets every root
SCAN_POINTS = 81
#: a coarser bracketing grid for the scan only (roots are refined on the exact metric)
_SCAN_GRID = MetricGrid(omega_min=1e-2, omega_max=1e7, per_decade=40)


@dataclass(frozen=True)
class EffortRule:
    """``||H_ru^n||_inf`` [dB] along ``K_d = kd(K_p)`` on ``[lo, hi]``.

    Parameters
    ----------
    spec : LoopSpec
        Loop whose nominal model is used (``w_c`` plays no role); no loop delay.
    kd : callable
        The damping rule ``K_p -> K_d`` (the fit the NLP uses).
    lo, hi : float
        ``K_p`` range of the scan [-].

    Attributes
    ----------
    kp, effort_db : numpy.ndarray
        The scan (``effort_db`` from a coarser grid: a bracket, not a result).
    monotone : bool
        The scanned norm never decreases; only then is :meth:`kp_max` defined.
    """

    spec: LoopSpec
    kd: Callable[[float], float]
    lo: float
    hi: float
    kp: np.ndarray = field(init=False, repr=False)
    effort_db: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.spec.delay != 0.0:
            raise ValueError("with a loop delay the nominal effort depends on w_c: no K_p bound")
        kp = np.linspace(self.lo, self.hi, SCAN_POINTS)
        omega = _SCAN_GRID.omega()
        eff = np.array([nominal_effort_db(self.spec, self._design(k), omega) for k in kp])
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "effort_db", eff)

    def _design(self, Kp: float) -> Design:
        return Design(Kp=float(Kp), Kd=max(float(self.kd(Kp)), 0.0), wc=1.0)  # w_c is irrelevant here

    @property
    def monotone(self) -> bool:
        """Whether the scanned norm is non-decreasing in ``K_p`` (0.01 dB slack for the coarse grid)."""
        return bool(np.all(np.diff(self.effort_db) > -1e-2))

    def effort(self, Kp: float) -> float:
        """Exact ``||H_ru^n||_inf`` [dB] at ``K_p`` on the rule."""
        return nominal_effort_db(self.spec, self._design(Kp))

    def kp_max(self, level_db: float) -> float:
        """Largest ``K_p`` in ``[lo, hi]`` meeting ``effort <= level_db`` exactly; ``-inf`` if none.

        Raises
        ------
        ValueError
            If the scan is not monotone (use sampled constraints instead).
        """
        from scipy.optimize import brentq

        if not self.monotone:
            raise ValueError("the nominal effort is not monotone along the damping rule")
        if self.effort(self.lo) > level_db:
            return -np.inf
        if self.effort(self.hi) <= level_db:
            return self.hi
        above = int(np.argmax(self.effort_db > level_db))  # first scan point above the level
        a, b = self.kp[max(above - 1, 0)], self.kp[above]
        if self.effort(a) > level_db:  # the coarse scan overestimated; search from the start
            a = self.lo
        if self.effort(b) <= level_db:
            b = self.hi
        root = float(brentq(lambda k: self.effort(k) - level_db, a, b, xtol=1e-12, rtol=1e-14))
        # Brent's last iterate may sit on either side of the root: return one that meets the level
        for k in (root, root - 4e-12 * (1.0 + abs(root))):
            if self.effort(k) <= level_db:
                return k
        return float(a)
