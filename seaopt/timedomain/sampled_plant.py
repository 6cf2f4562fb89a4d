"""Zero-order-hold sampling of a continuous SISO plant with an input delay (modified z-transform).

Over a sample ``[t_k, t_k + Ts]`` the plant input is the previous command on ``[0, t_c]`` and the
current one after, ``n`` whole samples late: ``x+ = A_d x + b_now a_k + b_prev a_{k-1}`` with
``a_k = u_{k-n}`` for the delay ``n Ts + t_c``. The plant is realised from the loaded plant's
polynomials (balanced observable form), independently of the simulator's physical states
(:mod:`seaopt.timedomain.sim_plant`), so tests comparing the two check both.

Times in s, frequencies in rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..loop.model import Load, SEAParams, loaded_plant, lumped_actuator, three_body_actuator
from ..loop.systems import realise
from .simulation_spec import SimulationSpec

__all__ = ["SampledPlant", "Realisation", "realise_plant", "sample_plant", "plant_polynomials"]


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix: Taylor series after scaling to norm <= 1/2, then squaring.

    20 terms at norm 1/2 leave a truncation below 1e-25. Written out because
    ``scipy.linalg.expm`` took ~20 ms per 5 x 5 matrix on the shared development machine
    (its Pade routine), and the delay-margin scan needs hundreds.
    """
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if M.size else 0.0
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    X = M / 2.0**squarings
    E = np.eye(M.shape[0])
    for k in range(20, 0, -1):  # Horner: I + X/1 (I + X/2 (I + ...))
        E = np.eye(M.shape[0]) + X @ E / k
    for _ in range(squarings):
        E = E @ E
    return E


def _flow(A: np.ndarray, b: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A t}, Gamma(t) b)``: state transition and the effect of a unit input held for ``t``."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    E = _expm(M * t)
    return E[:n, :n], E[:n, n]


@dataclass(frozen=True, kw_only=True, eq=False)
class SampledPlant:
    """ZOH sampling of one continuous SISO plant with input delay ``n Ts + tc``.

    Attributes
    ----------
    Ad : numpy.ndarray
        State transition over one sample.
    b_now, b_prev : numpy.ndarray
        Effect of the command applied this sample (from ``t_k + tc``) and of the previous one
        (on ``[t_k, t_k + tc]``).
    b_tot : numpy.ndarray
        An input held over the whole sample without delay (the disturbance).
    c : numpy.ndarray
        Output row.
    n : int
        Whole samples of delay.
    """

    Ad: np.ndarray
    b_now: np.ndarray
    b_prev: np.ndarray
    b_tot: np.ndarray
    c: np.ndarray
    n: int

    def response(self, omega: np.ndarray, Ts: float, delayed: bool = True) -> np.ndarray:
        """``c (zI - A_d)^-1 (b_now z^-n + b_prev z^-n-1)`` (or ``b_tot``) at ``z = e^{j omega Ts}``.

        ``omega`` in rad/s, ``Ts`` in s; ``delayed=False`` is the undelayed input (the disturbance).
        """
        z = np.exp(1j * np.asarray(omega, dtype=float) * Ts)
        M = z[:, None, None] * np.eye(len(self.c))[None] - self.Ad[None]
        if delayed:
            rhs = self.b_now[None, :] + self.b_prev[None, :] / z[:, None]
            scale = z ** (-self.n)
        else:
            rhs, scale = np.broadcast_to(self.b_tot, (z.size, len(self.c))).astype(complex), np.ones_like(z)
        return np.einsum("j,kj->k", self.c, np.linalg.solve(M, rhs[..., None])[..., 0]) * scale


class Realisation(NamedTuple):
    """Continuous SISO plant ``dx = A x + b u``, ``y = c x``."""

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray


def realise_plant(num: Sequence[float], den: Sequence[float]) -> Realisation:
    """Balanced observable realisation of ``num / den`` (highest power first)."""
    sys = realise([list(num)], list(den), ["u"], "y")
    return Realisation(np.asarray(sys.A), np.asarray(sys.B)[:, 0], np.asarray(sys.C)[0])


def sample_plant(plant: Realisation, Ts: float, delay_s: float) -> SampledPlant:
    """Modified z-transform: over a sample the previous command acts on ``[0, tc]``, this one after.

    ``Ts`` is the sample time and ``delay_s = n Ts + tc`` the input delay [s], any value >= 0.
    """
    A, b, c = plant
    n = int(math.floor(delay_s / Ts + 1e-9))  # whole samples; the rest delays within the sample
    tc = min(max(delay_s - n * Ts, 0.0), Ts)
    if tc >= Ts * (1.0 - 1e-12):
        n, tc = n + 1, 0.0
    Ad, b_tot = _flow(A, b, Ts)
    if tc == 0.0:
        return SampledPlant(Ad=Ad, b_now=b_tot, b_prev=np.zeros_like(b), b_tot=b_tot, c=c, n=n)
    E_rest, b_now = _flow(A, b, Ts - tc)  # held on [tc, Ts]
    _, g_prev = _flow(A, b, tc)  # held on [0, tc], then free for Ts - tc
    return SampledPlant(Ad=Ad, b_now=b_now, b_prev=E_rest @ g_prev, b_tot=b_tot, c=c, n=n)


def plant_polynomials(params: SEAParams, spec: SimulationSpec, load: Load) -> tuple[list[float], list[float]]:
    """Loaded plant ``tau_m -> tau`` of ``spec.plant_model`` (``s`` cancelled), highest power first."""
    act = lumped_actuator(params) if spec.plant_model == "lumped" else three_body_actuator(params, spec.I_g)
    num, den = loaded_plant(act, load.I_l, load.d_l)
    return [float(x) for x in num], [float(x) for x in den]
