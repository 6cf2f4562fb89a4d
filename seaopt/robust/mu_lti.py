"""mu and scenario views of any LTI controller ``u = K_1 r + K_2 y`` (e.g. a D-K design, issue 7).

The PD + DOB designs are analysed by :func:`seaopt.robust.mu_analysis.analyse_design`; a general
controller is given as a python-control system and enters the robust-performance ``M``
through its frequency response (:func:`seaopt.robust.interconnection.controller_rp_matrix`), and
closed-loop stability per load comes from the poles of the state-space interconnection.
A test holds this route to the PD + DOB one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..loop.responses import frequency_response
from ..loop.sampled import split_origin
from ..problem import TuningProblem
from ..references import PREVIOUS_DESIGN
from .interconnection import RobustSetup, controller_rp_matrix
from .mu import mu_bounds
from .mu_analysis import N_SCENARIO_LOADS
from .mu_nlp import analysis_grid

__all__ = ["ControllerMu", "analyse_controller"]


@dataclass(frozen=True)
class ControllerMu:
    """mu and scenario views of any LTI controller ``u = K_1 r + K_2 y`` (e.g. a D-K design).

    Attributes
    ----------
    name : str
        Label.
    omega : numpy.ndarray
        Analysis grid [rad/s].
    rs, rp_upper, rp_lower : numpy.ndarray
        RS mu and RP mu bounds per frequency (setup's model).
    scenario_perf : numpy.ndarray
        ``(n_loads, n_omega)`` weighted deviation ``|W_e (H_ry(I_l) - W_f)|`` of sampled loads.
    loads : numpy.ndarray
        Their inertias [kg m^2].
    spectral_abscissa : tuple of float
        Largest real part of the closed-loop poles per load, an explained origin mode
        (one pole within 1e-9 of 0: the controller's integrator on the free load's zero) excluded [rad/s].
    """

    name: str
    omega: np.ndarray = field(repr=False)
    rs: np.ndarray = field(repr=False)
    rp_upper: np.ndarray = field(repr=False)
    rp_lower: np.ndarray = field(repr=False)
    scenario_perf: np.ndarray = field(repr=False)
    loads: np.ndarray = field(repr=False)
    spectral_abscissa: tuple[float, ...]

    @property
    def stable_loads(self) -> tuple[bool, ...]:
        """Pole-based stability of every sampled load."""
        return tuple(a < 0.0 for a in self.spectral_abscissa)

    @property
    def rp_peak(self) -> float:
        """Peak RP mu upper bound."""
        return float(np.max(self.rp_upper))

    @property
    def scenario_peak(self) -> float:
        """Worst weighted deviation over the sampled loads."""
        return float(np.max(self.scenario_perf))


def _closed_loop_abscissa(plant: Any, K: Any) -> float:
    """Spectral abscissa of ``y = P u``, ``u = K_1 r + K_2 y`` in state space (one origin pole explained)."""
    import control as ct

    P, Kss = ct.ss(plant), ct.ss(K)
    Ap, Bp, Cp = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C)
    Ak, Bk, Ck, Dk = (np.asarray(m) for m in (Kss.A, Kss.B, Kss.C, Kss.D))
    by, dy = Bk[:, 1:2], float(Dk[0, 1])
    A = np.block([[Ap + dy * Bp @ Cp, Bp @ Ck], [by @ Cp, Ak]])
    eig = np.linalg.eigvals(A)
    n_origin, rest = split_origin(eig)
    rest = rest if n_origin == 1 else eig  # only one origin pole is explained
    return float(np.max(rest.real)) if rest.size else -math.inf


def analyse_controller(problem: TuningProblem, setup: RobustSetup, name: str, controller: Any, *,
                       omega: np.ndarray | None = None, Wf: np.ndarray | None = None) -> ControllerMu:
    """The mu and scenario views of a python-control controller (inputs ``(r, y)``, output ``u``).

    ``Wf`` is the ideal response on ``omega`` (default: the setup's reference design's nominal
    ``H_ry^n``, or, without one, the report's PD ``K_p = 3, K_d = 0.019`` nominal loop, the
    report's mu-synthesis target). Closed-loop stability per load from the poles of the
    state-space interconnection with the loaded plant.
    """
    import control as ct

    from ..loop.model import loaded_plant

    spec = problem.spec()
    w = analysis_grid(600) if omega is None else np.asarray(omega, dtype=float)
    if Wf is None:
        ref = setup.reference or PREVIOUS_DESIGN
        Wf = frequency_response(dataclasses.replace(spec, delay=0.0), "H_ry", ref, w, None)
    M = controller_rp_matrix(controller, setup.plant(spec.nominal, w, spec.delay), setup.perf, w, Wf)
    b = mu_bounds(M, [(1, 1), (1, 1)])
    loads = setup.range.inertias(N_SCENARIO_LOADS)
    resp = np.asarray(controller(1j * w))
    We = setup.perf.response(w)
    perf, absc = [], []
    for i in loads:
        num, den = loaded_plant(spec.actuator, float(i), setup.range.d_l)
        s = 1j * w
        P = np.polyval(np.asarray(num, dtype=float), s) / np.polyval(np.asarray(den, dtype=float), s)
        if spec.delay > 0.0:
            P = P * np.exp(-spec.delay * s)
        perf.append(np.abs(We * (P * resp[0, 0] / (1.0 - resp[0, 1] * P) - Wf)))
        absc.append(_closed_loop_abscissa(ct.tf(np.asarray(num, dtype=float), np.asarray(den, dtype=float)),
                                          controller))
    return ControllerMu(name=name, omega=w, rs=np.abs(M[:, 0, 0]), rp_upper=b.upper, rp_lower=b.lower,
                        scenario_perf=np.array(perf), loads=loads, spectral_abscissa=tuple(absc))
