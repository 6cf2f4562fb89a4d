"""The robust-performance interconnection of a controller with the uncertain plant (issue 7).

The uncertain plant of :mod:`seaopt.robust.uncertainty` (exact LFT in ``1 / I_l`` or the
multiplicative cover) is written as ``z = g11 w + g12 u``, ``y = g21 w + g22 u``,
``w = Delta z`` (:class:`PlantLFT`). Closing it with a controller
``u = (kr r - ky y) / kden`` and weighting the tracking deviation from an ideal
response, ``e = W_e (y - W_f r)`` (:class:`PerformanceWeight`), gives the 2x2
robust-performance ``M`` whose structured singular value :mod:`seaopt.robust.mu` bounds.
:func:`rp_entries` writes ``M`` once, in generic arithmetic, for numpy (the analysis)
and for CasADi (the mu NLP); :class:`RobustSetup` bundles range, models, weight and
reference.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.maps import Factors
from ..loop.model import Actuator
from ..loop.poly import polyval
from ..loop.responses import LoopSpec, build_factors, frequency_response
from .uncertainty import (
    DEFAULT_RANGE,
    LoadRange,
    MultiplicativeWeight,
    ParametricLFT,
    finite_number,
    fit_multiplicative_weight,
    parametric_lft,
    relative_error,
)

__all__ = [
    "PerformanceWeight",
    "UncertaintyModel",
    "PlantLFT",
    "plant_lft",
    "rp_entries",
    "pd_dob_controller",
    "own_reference",
    "controller_rp_matrix",
    "stack_entries",
    "worst_case_gain",
    "nominal_factors",
    "rp_matrix",
    "RobustSetup",
    "robust_setup",
]


@dataclass(frozen=True, kw_only=True)
class PerformanceWeight:
    """Error weight ``W_e(s) = (s / M + omega_e) / (s + omega_e A)`` of the tracking deviation.

    ``e = W_e (y - W_f r)``: torque deviation per reference torque [-] from the ideal
    response ``W_f``. ``|e| <= 1`` means ``|y - W_f r| <= |W_e|^-1``: at most ``A`` (relative)
    at low frequency, crossing 100 % near ``omega_e``, at most ``M`` at high frequency.

    Parameters
    ----------
    dc_error : float
        ``A``, allowed relative deviation at DC [-] (default 0.1: 10 %).
    hf_error : float
        ``M``, allowed relative deviation at high frequency [-] (default 2: the loop may
        do anything there, the reference has no content).
    omega : float
        ``omega_e`` [rad/s] (default 40, the report's minimum bandwidth: up to it the
        deviation must stay below about 100 %).
    """

    dc_error: float = 0.1
    hf_error: float = 2.0
    omega: float = 40.0

    def __post_init__(self) -> None:
        for name in ("dc_error", "hf_error", "omega"):
            value = finite_number(name, getattr(self, name))
            if value <= 0.0:
                raise ValidationError(f"`uncertainty.{name}` must be positive, got {value!r}")
        if not self.dc_error < self.hf_error:
            raise ValidationError(
                f"`uncertainty.dc_error` ({self.dc_error!r}) must be below hf_error ({self.hf_error!r})"
            )

    @property
    def num(self) -> tuple[float, float]:
        """Numerator coefficients."""
        return (1.0 / self.hf_error, self.omega)

    @property
    def den(self) -> tuple[float, float]:
        """Denominator coefficients."""
        return (1.0, self.omega * self.dc_error)

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``W_e(j omega)``, shape ``(n_omega,)``."""
        s = 1j * np.asarray(omega, dtype=float)
        return polyval(list(self.num), s) / polyval(list(self.den), s)


UncertaintyModel = Literal["lft", "multiplicative"]


@dataclass(frozen=True)
class PlantLFT:
    """The uncertain plant as ``z = g11 w + g12 u``, ``y = g21 w + g22 u``, ``w = Delta z``.

    Arrays ``(n_omega,)`` on ``j omega`` (the plant's delay, if any, is in ``g21, g22``).
    ``"lft"``: :class:`ParametricLFT` with ``delta_r`` taken complex, ``|Delta| <= 1``
    (``g12 = 1``); ``"multiplicative"``: ``g11 = 0``, ``g12 = W``, ``g21 = g22 = P_n``.
    """

    model: str
    g11: np.ndarray
    g12: np.ndarray
    g21: np.ndarray
    g22: np.ndarray


def plant_lft(model: UncertaintyModel, act: Actuator, omega: np.ndarray, *,
              lft: ParametricLFT | None = None, weight: MultiplicativeWeight | None = None,
              delay: float = 0.0) -> PlantLFT:
    """The uncertain plant of ``model`` on a grid (see :class:`PlantLFT`).

    Raises
    ------
    ValidationError
        For an unknown model, or a missing ``lft`` / ``weight``.
    """
    w = np.asarray(omega, dtype=float)
    s = 1j * w
    dly = np.exp(-delay * s) if delay > 0.0 else np.ones_like(s)
    if model == "lft":
        if lft is None:
            raise ValidationError("uncertainty model 'lft' needs its ParametricLFT")
        g11, g21, g22 = lft.entries(w)
        return PlantLFT("lft", g11, np.ones_like(s), g21 * dly, g22 * dly)
    if model == "multiplicative":
        if weight is None:
            raise ValidationError("uncertainty model 'multiplicative' needs its MultiplicativeWeight")
        Pn = polyval(list(act.torque_num), s) / polyval(list(act.den), s)
        return PlantLFT("multiplicative", 0.0 * s, weight.response(w), Pn * dly, Pn * dly)
    raise ValidationError(f"`uncertainty.model` must be 'lft' or 'multiplicative', got {model!r}")


def rp_entries(g: tuple[Any, Any, Any, Any], kr: Any, ky: Any, kden: Any, We: Any, Wf: Any
               ) -> tuple[Any, Any, Any, Any]:
    """Entries ``(m11, m12, m21, m22)`` of the robust-performance ``M``, written once.

    ``g = (g11, g12, g21, g22)`` is the uncertain plant (:class:`PlantLFT`), the controller
    is ``u = (kr r - ky y) / kden`` and the performance output ``e = W_e (y - W_f r)``.
    With ``S = kden + ky g22``, eliminating ``u`` and ``y``:

        m11 = g11 - g12 ky g21 / S      m12 = g12 kr / S
        m21 = W_e g21 kden / S          m22 = W_e (g22 kr / S - W_f)

    Generic arithmetic: numpy complex arrays and CasADi :class:`~seaopt.loop.cx.Cx` both work.
    For the PD + DOB loop (:func:`pd_dob_controller`) ``kden = 1 - Q``: multiplying through
    by it keeps every term finite where ``1 - Q`` vanishes. For the multiplicative model
    these are ``m11 = W H_ny^n``, ``m12 = W H_ru^n``, ``m21 = W_e H_dy^n``,
    ``m22 = W_e (H_ry^n - W_f)`` (tested), and for every load ``F_u(M, Delta(I_l)) =
    W_e (H_ry(I_l) - W_f)`` exactly (tested for both models).
    """
    g11, g12, g21, g22 = g
    S = kden + ky * g22
    return g11 - g12 * ky * g21 / S, g12 * kr / S, We * g21 * kden / S, We * (g22 * kr / S - Wf)


def pd_dob_controller(f: Factors) -> tuple[Any, Any, Any]:
    """``(kr, ky, kden)`` of the PD + DOB law: ``u (1 - Q) = (lambda + K_p) r - (C + Q P_n^-1) y``."""
    return f.gain, f.C + f.Q / f.Pn, f.Sq


def own_reference(f: Factors) -> Any:
    """The design's own nominal tracking ``H_ry^n = (lambda + K_p) P_n / (1 + P_n C)`` (no delay)."""
    return f.gain * f.Pn / (1.0 + f.Pn * f.C)


def stack_entries(m11: np.ndarray, m12: np.ndarray, m21: np.ndarray, m22: np.ndarray) -> np.ndarray:
    """``(nf, 2, 2)`` complex ``M`` from its four ``(nf,)`` entries."""
    return np.stack([np.stack([m11, m12], -1), np.stack([m21, m22], -1)], -2).astype(complex)


def worst_case_gain(m11: np.ndarray, m12: np.ndarray, m21: np.ndarray, m22: np.ndarray) -> np.ndarray:
    """``max_{|Delta| <= 1} |F_u(M, Delta)|`` per frequency, exact (inf where ``|m11| >= 1``).

    ``Delta -> m12 m21 Delta / (1 - m11 Delta)`` maps the unit disk onto the disk of
    centre ``m12 m21 conj(m11) / (1 - |m11|^2)`` and radius ``|m12 m21| / (1 - |m11|^2)``.
    This is the worst performance the *cover* admits, between the sampled loads and mu.
    """
    a2 = np.abs(m11) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        centre = m12 * m21 * np.conj(m11) / (1.0 - a2)
        radius = np.abs(m12 * m21) / (1.0 - a2)
        out = np.abs(m22 + centre) + radius
    return np.where(a2 < 1.0, out, np.inf)


def nominal_factors(spec: LoopSpec, design: Design, omega: np.ndarray) -> Factors:
    """The nominal loop's :class:`~seaopt.loop.maps.Factors` as numpy arrays on ``j omega``."""
    s = 1j * np.asarray(omega, dtype=float)

    def ratio(num: Any, den: Any) -> np.ndarray:
        return polyval(num, s) / polyval(den, s) + 0.0 * s

    delay = np.exp(-spec.delay * s) if spec.delay > 0.0 else None
    return build_factors(spec, ratio, design.Kp, design.Kd, design.wc, None, delay)


def rp_matrix(
    spec: LoopSpec,
    design: Design,
    plant: PlantLFT,
    perf: PerformanceWeight,
    omega: np.ndarray,
    reference: Design | None = None,
) -> np.ndarray:
    """Robust-performance ``M(j omega)`` of a PD + DOB design, shape ``(n_omega, 2, 2)``.

    Block structure ``[(1, 1), (1, 1)]``: the load uncertainty first, the performance
    block last (:func:`seaopt.robust.mu.mu_bounds`' convention). ``reference=None`` uses the
    design's own nominal tracking as ``W_f`` (robust transparency: the loaded loop should
    behave as the nominal one the design was made for); a :class:`Design` uses that
    design's nominal ``H_ry^n`` (e.g. the report's PD ``K_p = 3, K_d = 0.019``).
    ``plant`` must be on the same ``omega``.
    """
    w = np.asarray(omega, dtype=float)
    f = nominal_factors(spec, design, w)
    Wf = own_reference(f) if reference is None else frequency_response(
        dataclasses.replace(spec, delay=0.0), "H_ry", reference, w, None)
    g = (plant.g11, plant.g12, plant.g21, plant.g22)
    return stack_entries(*rp_entries(g, *pd_dob_controller(f), perf.response(w), Wf))


def controller_rp_matrix(controller: Any, plant: PlantLFT, perf: PerformanceWeight, omega: np.ndarray,
                         Wf: np.ndarray) -> np.ndarray:
    """``M(j omega)`` for any LTI controller given as a python-control system.

    ``controller`` has inputs ``(r, y)`` and output ``u`` (``u = K_1 r + K_2 y``, so
    ``kr = K_1``, ``ky = -K_2``); ``Wf`` is the ideal response on ``omega``. Shape ``(n_omega, 2, 2)``.
    """
    w = np.asarray(omega, dtype=float)
    resp = np.asarray(controller(1j * w))  # (n_out, n_in, n_omega)
    if resp.ndim != 3 or resp.shape[:2] != (1, 2):
        raise ValidationError(
            f"controller must have inputs (r, y) and one output u, got shape {resp.shape[:2]}")
    g = (plant.g11, plant.g12, plant.g21, plant.g22)
    return stack_entries(*rp_entries(g, resp[0, 0], -resp[0, 1], np.ones_like(resp[0, 0]),
                                     perf.response(w), Wf))


@dataclass(frozen=True)
class RobustSetup:
    """Everything the mu views need: the range, its two models, the performance weight.

    Build it with :func:`robust_setup`. ``model`` selects the uncertainty the mu tests use.
    """

    range: LoadRange
    model: UncertaintyModel
    lft: ParametricLFT
    weight: MultiplicativeWeight
    perf: PerformanceWeight
    reference: Design | None

    def plant(self, act: Actuator, omega: np.ndarray, delay: float = 0.0,
              model: UncertaintyModel | None = None) -> PlantLFT:
        """The uncertain plant on ``omega`` (``model`` overrides the setup's)."""
        return plant_lft(model or self.model, act, omega, lft=self.lft, weight=self.weight, delay=delay)

    def matrix(self, spec: LoopSpec, design: Design, omega: np.ndarray,
               model: UncertaintyModel | None = None) -> np.ndarray:
        """Robust-performance ``M`` of a PD + DOB design, ``(n_omega, 2, 2)``."""
        return rp_matrix(spec, design, self.plant(spec.nominal, omega, spec.delay, model), self.perf,
                         omega, self.reference)

    def deltas(self, act: Actuator, I_l: np.ndarray, omega: np.ndarray,
               model: UncertaintyModel | None = None) -> np.ndarray:
        """``Delta(j omega)`` reproducing each load exactly, ``(n_loads, n_omega)``."""
        if (model or self.model) == "lft":
            d = self.lft.delta_of(I_l).astype(complex)
            return np.broadcast_to(d[:, None], (d.size, np.size(omega))).copy()
        return relative_error(act, I_l, omega, self.range.d_l) / self.weight.response(omega)[None, :]


def robust_setup(
    act: Actuator,
    rng: LoadRange = DEFAULT_RANGE,
    *,
    model: UncertaintyModel = "lft",
    perf: PerformanceWeight | None = None,
    reference: Design | None = None,
    safety: float = 1.1,
) -> RobustSetup:
    """Fit the weight, build the LFT and bundle them (see :class:`RobustSetup`).

    Raises
    ------
    ValidationError
        For an unknown model (and from the range, weight and safety checks).
    """
    if model not in ("lft", "multiplicative"):
        raise ValidationError(f"`uncertainty.model` must be 'lft' or 'multiplicative', got {model!r}")
    weight = fit_multiplicative_weight(act, rng, safety=safety)
    return RobustSetup(rng, model, parametric_lft(act, rng), weight, perf or PerformanceWeight(), reference)
