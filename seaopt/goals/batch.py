"""The gridded guess's context: every design of a guess grid on one sampled log grid.

Goals evaluate their sampled metric on a :class:`GuessBatch` (:meth:`seaopt.goals.base.Goal.sampled`);
responses, DC values and sampled margins are computed once per batch and shared.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from typing import Any

import numpy as np

from ..loop.batch_responses import batch_factors, batch_response
from ..loop.controller import Design
from ..loop.maps import MAP_FUNCTIONS
from ..loop.model import Load
from ..loop.poly import Leading
from ..loop.responses import LoopSpec, build_factors
from ..loop.sampled import first_crossings

__all__ = ["GuessBatch"]


class GuessBatch:
    """Every design of a guess grid, evaluated on one log grid; responses cached per map and load.

    Parameters
    ----------
    spec : LoopSpec
        The loop.
    Kp, Kd, wc : numpy.ndarray
        One entry per design.
    omega : numpy.ndarray
        The sampling grid [rad/s].
    grid : (numpy.ndarray, numpy.ndarray, numpy.ndarray), optional
        ``Kp``, ``Kd``, ``wc`` as arrays that broadcast to the designs in C order (e.g. shapes
        ``(N1, 1)``, ``(N1, 1)``, ``(1, N2)``): the responses are then evaluated factor by factor
        on the tunables each depends on, with the same numbers.
    """

    def __init__(self, spec: LoopSpec, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray,
                 omega: np.ndarray, grid: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> None:
        self.spec, self.Kp, self.Kd, self.wc, self.omega = spec, Kp, Kd, wc, omega
        self._grid = (Kp, Kd, wc) if grid is None else grid
        self._cache: dict[Hashable, Any] = {}

    @property
    def designs(self) -> list[Design]:
        """One :class:`~seaopt.loop.controller.Design` per entry (made on first use)."""
        return self.cached("designs", lambda: [Design(Kp=float(a), Kd=float(c), wc=float(w))
                                               for a, c, w in zip(self.Kp, self.Kd, self.wc, strict=True)])

    def cached(self, key: Hashable, make: Callable[[], Any]) -> Any:
        """``make()``, computed once per batch and then recalled by ``key``.

        Goals use it for what they evaluate on the whole batch (e.g. the step responses of every
        design), so that several goals share it.

        Parameters
        ----------
        key : hashable
            Names the value; a tuple starting with what it is, e.g. ``("step", "H_ry", load)``.
        make : callable
            Builds the value on first use.

        Returns
        -------
        object
            The stored value.
        """
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def response(self, name: str, load: Load | None) -> np.ndarray:
        """``H(j omega)`` of every design, shape ``(designs, omega)``; ``load=None``: the nominal loop."""
        factors = self.cached(("factors", load),
                              lambda: batch_factors(self.spec, *self._grid, self.omega, load))
        return self.cached(("resp", name, load), lambda: batch_response(self.spec, name, *self._grid,
                                                                        self.omega, load, factors))

    def dc(self, name: str, load: Load | None) -> np.ndarray:
        """Exact DC values of every design (:func:`batch_dc_value`)."""
        return self.cached(("dc", name, load),
                           lambda: batch_dc_value(self.spec, name, self.Kp, self.Kd, self.wc, load))

    def first_crossing(self, name: str, load: Load | None, level: np.ndarray) -> np.ndarray:
        """First frequency where ``|H|`` crosses ``level`` (one per design), interpolated."""
        return np.atleast_1d(first_crossings(self.omega, np.abs(self.response(name, load)), level))

    def margins(self, load: Load) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sampled PM [deg], DM [s] and the gain margin closest to 0 dB [dB] over every crossing."""
        return self.cached(("margins", load), lambda: _sampled_margins(self.response("L", load), self.omega))


def batch_dc_value(spec: LoopSpec, name: str, Kp: np.ndarray, Kd: np.ndarray, wc: np.ndarray,
                   load: Load | None) -> np.ndarray:
    """:func:`seaopt.loop.responses.dc_value` of many designs: one array evaluation per zero pattern.

    The limit's order depends on which tunables are exactly zero (``K_p = 0`` sits on the guess
    grid), so the designs are grouped by that pattern and each group's exact zeros enter as the
    number 0, the structural zero :class:`~seaopt.loop.poly.Leading` recognises.
    """
    fn = MAP_FUNCTIONS[name]
    pair = None if load is None else (load.I_l, load.d_l)
    params = [np.asarray(v, dtype=float) for v in (Kp, Kd, wc)]
    pattern = np.stack([p == 0.0 for p in params], axis=1)
    out = np.empty(params[0].size)
    for zeros in {tuple(row) for row in pattern.tolist()}:
        group = np.all(pattern == np.array(zeros), axis=1)
        kp, kd, w = (0.0 if z else p[group] for z, p in zip(zeros, params, strict=True))
        lead = Leading.lift(fn(build_factors(spec, Leading.ratio, kp, kd, w, pair)))
        value = np.copysign(np.inf, lead.coef) if lead.order < 0 else lead.limit()
        out[group] = np.broadcast_to(np.asarray(value, dtype=float), (int(group.sum()),))
    return out


def _sampled_margins(L: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # every crossing of every design at once; candidates in row-major order, as a loop would see them
    n = L.shape[0]
    pm, dm, gm = np.full(n, np.inf), np.full(n, np.inf), np.full(n, np.inf)
    mag = np.abs(L)
    with np.errstate(invalid="ignore"):
        side = np.sign(mag - 1.0)  # the sign of log |L|, without a log per point
    r, i = np.nonzero(side[:, :-1] != side[:, 1:])
    with np.errstate(divide="ignore", invalid="ignore"):
        la, lb = np.log(mag[r, i]), np.log(mag[r, i + 1])
    t = la / (la - lb)
    w = omega[i] * (omega[i + 1] / omega[i]) ** t
    theta = np.angle(L[r, i]) + t * np.angle(L[r, i + 1] / L[r, i])
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    np.minimum.at(pm, r, 180.0 - np.abs(np.degrees(theta)))
    np.minimum.at(dm, r, ((theta + math.pi) % (2 * math.pi)) / w)
    im = L.imag
    r, i = np.nonzero(np.sign(im[:, :-1]) != np.sign(im[:, 1:]))
    t = im[r, i] / (im[r, i] - im[r, i + 1])
    re = L[r, i].real + t * (L[r, i + 1].real - L[r, i].real)
    for row, value in zip(r[re < 0.0], re[re < 0.0], strict=True):  # the one closest to 0 dB
        g = -20.0 * math.log10(-value)
        if abs(g) < abs(gm[row]):
            gm[row] = g
    return pm, dm, gm
