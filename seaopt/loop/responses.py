"""Evaluating the closed-loop maps of the PD + DOB torque loop (formulation.md section 3).

The maps are written once, as formulas of a :class:`~seaopt.loop.maps.Factors` record
(:mod:`seaopt.loop.maps`); :class:`LoopSpec` is the loop they belong to, and this module supplies
the factors' values in each arithmetic:

- :func:`frequency_response` - numpy complex arrays on a frequency grid (:func:`response_function`
  also Python complex numbers at one frequency, for root finding);
- :func:`seaopt.loop.responses_cx.casadi_map` - CasADi ``(re, im)`` pairs
  (:class:`seaopt.loop.cx.Cx`), symbolic in ``Kp, Kd, wc``, the load and the frequency;
- :func:`dc_value` / :func:`seaopt.loop.responses_cx.casadi_dc_value` - leading terms at
  ``s = 0`` (:class:`seaopt.loop.poly.Leading`), for exact DC limits where a free load makes
  the maps 0/0 at the origin.

A fourth, independent route (the block diagram in python-control) lives in
:mod:`seaopt.loop.systems`; the tests hold all of them to each other.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .controller import Design, QFilter, check_proper, feedforward_gain
from .maps import Factors, map_formula
from .measured import Correction, MeasuredPlant
from .model import Actuator, Load, check_nonnegative, loaded_plant
from .poly import Leading, polymul, polyval
from .refine import Response

__all__ = [
    "LoopSpec",
    "FactorPolynomials",
    "factor_polynomials",
    "evaluate_factors",
    "build_factors",
    "response_function",
    "array_factors",
    "grid_responses",
    "dc_values",
    "frequency_response",
    "frequency_responses",
    "load_pair",
    "delay_factor",
    "dc_value",
]

@dataclass(frozen=True)
class LoopSpec:
    """Structure of the loop, independent of the tunables and the load.

    Parameters
    ----------
    actuator : Actuator
        The plant being controlled (lumped, or three-body for robustness checks).
    nominal : Actuator
        The model inside the DOB (``P_n``) and the feedforward; usually the lumped one.
    filt : QFilter
        Shape of ``Q``.
    delay : float
        Loop delay ``T`` [s], >= 0: the plant receives the command ``u`` delayed,
        ``P(s) e^{-sT}`` (the input disturbance enters before the delay). Exact on a
        frequency grid (the factor ``e^{-j omega T}``; no Pade approximation is needed
        there); the python-control cross-check uses a high-order Pade block.
    measured : MeasuredPlant or None
        Measured responses of the loaded plant (:mod:`seaopt.loop.measured`): the maps then see
        the measured ``P e^{-sT}`` at each measured load, ``actuator`` standing for it where data
        cannot (``H_qly``, DC limits, poles, state space).
    """

    actuator: Actuator
    nominal: Actuator
    filt: QFilter
    delay: float = 0.0
    measured: MeasuredPlant | None = None

    def __post_init__(self) -> None:
        check_proper(self.filt, self.nominal)
        check_nonnegative("controller", "loop_delay_s", self.delay, "s")

    @property
    def lam(self) -> float:
        """Feedforward gain ``lambda = 1 / P_n(0)``."""
        return feedforward_gain(self.nominal)

    @property
    def correction(self) -> Correction | None:
        """``measured / model`` of the measured plant (``None`` without one; made once per model, delay)."""
        return None if self.measured is None else self.measured.correction(self.actuator, self.delay)


Ratio = Callable[[Sequence[Any], Sequence[Any]], Any]


@dataclass(frozen=True)
class FactorPolynomials:
    """Each factor of :class:`Factors` as ``(numerator, denominator)``, highest power first.

    The polynomials of one design and load, before any arithmetic type turns them into
    values; ``nominal`` marks the nominal loop, where the plant is ``P_n`` itself.
    """

    P: tuple[Sequence[Any], Sequence[Any]]
    Pn: tuple[Sequence[Any], Sequence[Any]]
    Pact: tuple[Sequence[Any], Sequence[Any]]
    Pql: tuple[Sequence[Any], Sequence[Any]]
    Q: tuple[Sequence[Any], Sequence[Any]]
    Sq: tuple[Sequence[Any], Sequence[Any]]
    C: tuple[Sequence[Any], Sequence[Any]]
    gain: tuple[Sequence[Any], Sequence[Any]]
    nominal: bool


def factor_polynomials(
    spec: LoopSpec, Kp: Any, Kd: Any, wc: Any, load: tuple[Any, Any] | None
) -> FactorPolynomials:
    """The polynomials of :class:`Factors` (``load = (I_l, d_l)``, or ``None`` for the nominal loop)."""
    act, nom, filt = spec.actuator, spec.nominal, spec.filt
    pn = (nom.torque_num, nom.den)
    # the nominal loop is the design model's own: P_n and its load-motion map
    plant = nom if load is None else act
    qden = filt.den(wc)
    return FactorPolynomials(
        P=pn if load is None else loaded_plant(act, load[0], load[1]),
        Pn=pn,
        Pact=pn if load is None else (act.torque_num, act.den),
        Pql=(polymul(plant.velocity_num, [1.0, 0.0]), plant.den),
        Q=(filt.num(wc), qden),
        Sq=(filt.complement_num(wc), qden),
        C=([Kd, Kp], [1.0]),
        gain=([spec.lam + Kp], [1.0]),
        nominal=load is None,
    )


def evaluate_factors(polys: FactorPolynomials, ratio: Ratio, delay: Any = None,
                     measured: Any = None) -> Factors:
    """:class:`Factors` with ``ratio(num, den)`` turning ``polys`` into values.

    ``delay`` is the value of ``e^{-sT}`` in the same arithmetic (``None``: no delay); it
    multiplies the plant as the controller sees it, never the model ``P_n`` inside the DOB.
    ``measured`` is the value of ``R = measured / model`` (:class:`seaopt.loop.measured.Correction`),
    which multiplies the loaded plant alone (``None``: the model is the plant).
    """
    Pn = ratio(*polys.Pn)
    P, Pact = (Pn, Pn) if polys.nominal else (ratio(*polys.P), ratio(*polys.Pact))
    if delay is not None:
        P, Pact = P * delay, Pact * delay
    if measured is not None and not polys.nominal:
        P = P * measured
    return Factors(
        P=P,
        Pn=Pn,
        Pact=Pact,
        Pql=ratio(*polys.Pql),
        Q=ratio(*polys.Q),
        Sq=ratio(*polys.Sq),
        C=ratio(*polys.C),
        gain=ratio(*polys.gain),
    )


def build_factors(
    spec: LoopSpec,
    ratio: Ratio,
    Kp: Any,
    Kd: Any,
    wc: Any,
    load: tuple[Any, Any] | None,
    delay: Any = None,
    measured: Any = None,
) -> Factors:
    """Assemble :class:`Factors` with ``ratio(num, den)`` turning polynomials into values.

    ``load = (I_l, d_l)`` gives the loaded plant, ``None`` the nominal one (``P = P_n``).
    ``delay`` is the value of ``e^{-sT}`` in the same arithmetic (``None``: no delay); it
    multiplies the plant as the controller sees it, never the model ``P_n`` inside the DOB.
    """
    return evaluate_factors(factor_polynomials(spec, Kp, Kd, wc, load), ratio, delay, measured)


def load_pair(load: Load | None) -> tuple[float, float] | None:
    """``(I_l, d_l)`` of ``load``, or ``None`` for the nominal loop."""
    return None if load is None else (load.I_l, load.d_l)


def frequency_response(
    spec: LoopSpec, name: str, design: Design, omega: np.ndarray, load: Load | None = None
) -> np.ndarray:
    """Complex frequency response of one map, shape ``(n_omega,)``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    name : str
        One of :data:`MAPS`.
    design : Design
        Tunables.
    omega : array_like
        Frequencies [rad/s], >= 0; at ``omega = 0`` the value is the exact DC limit
        (:func:`dc_value`), since a free load makes several maps 0/0 there.
    load : Load or None
        Load scenario; ``None`` gives the nominal map (``P = P_n``).
    """
    w = np.asarray(omega, dtype=float)
    at_dc = w == 0.0
    with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 at DC is replaced by the limit below
        h = np.asarray(response_function(spec, name, design, load)(w), dtype=complex)
    if np.any(at_dc):
        h = np.where(at_dc, dc_value(spec, name, design, load), h)
    return h


def response_function(
    spec: LoopSpec, name: str, design: Design, load: Load | None = None
) -> Response:
    """``omega -> H(j omega)`` of one map for one design and load (see :func:`frequency_response`).

    The polynomials are assembled once. Root finding and peak refinement call it at one
    frequency at a time, hundreds of times per design; a one-element ``omega`` runs the same
    formulas on Python complex numbers, which costs a fraction of one-element arrays, and a
    Python ``float`` ``omega`` gets the value itself, a ``complex`` (:mod:`seaopt.loop.refine`).
    """
    fn = map_formula(name)
    polys = factor_polynomials(spec, design.Kp, design.Kd, design.wc, load_pair(load))
    correction = None if load is None else spec.correction
    inertia = 0.0 if load is None else load.I_l

    def one(w: float) -> complex | None:
        """The value at one finite ``w > 0`` in complex arithmetic; ``None`` elsewhere or on a pole."""
        if not (math.isfinite(w) and w != 0.0):
            return None
        s1 = 1j * w
        delay1 = cmath.exp(-spec.delay * s1) if spec.delay > 0.0 else None
        r1 = None if correction is None else complex(correction.at(np.array([w]), inertia)[0])
        try:
            return complex(fn(evaluate_factors(polys, lambda num, den: polyval(num, s1) / polyval(den, s1),
                                               delay1, r1)))
        except ZeroDivisionError:  # a pole exactly there: numpy's inf/nan, as on any grid
            return None

    def response(omega: Any) -> Any:
        if type(omega) is float:
            value = one(omega)
            return value if value is not None else complex(response(np.array([omega]))[0])
        w = np.asarray(omega, dtype=float)
        if w.size == 1:
            value = one(float(w.reshape(-1)[0]))
            if value is not None:
                return np.full(w.shape, value)
        return np.asarray(fn(array_factors(spec, polys, w, load)), dtype=complex)

    return response


def array_factors(spec: LoopSpec, polys: FactorPolynomials, omega: np.ndarray, load: Load | None) -> Factors:
    """:class:`Factors` of ``polys`` as numpy arrays at the frequencies ``omega`` [rad/s].

    The array evaluation of :func:`response_function` (and, with ``omega`` on the last of several
    axes and polynomials of arrays of designs, of :func:`seaopt.loop.batch_responses.batch_factors`);
    ``load`` as there (it selects the measured correction of its inertia, ``None``: the nominal loop).
    """
    w = np.asarray(omega, dtype=float)
    s = 1j * w

    def ratio(num: Sequence[Any], den: Sequence[Any]) -> np.ndarray:
        return polyval(num, s) / polyval(den, s) + 0.0 * s

    correction = None if load is None else spec.correction
    r = None if correction is None else correction.at(w, 0.0 if load is None else load.I_l)
    return evaluate_factors(polys, ratio, delay_factor(spec, s), r)


def grid_responses(spec: LoopSpec, names: Sequence[str], design: Design, omega: np.ndarray,
                   load: Load | None = None) -> dict[str, np.ndarray]:
    """Several maps on one grid ``omega`` [rad/s] from one evaluation of their factors.

    Each value is what :func:`response_function` of that map returns for ``omega`` (to the bit):
    the factors are the same for every map of one design and load, so they are evaluated once.
    """
    w = np.asarray(omega, dtype=float)
    if w.size == 1:  # response_function's one-frequency arithmetic rounds differently
        return {name: response_function(spec, name, design, load)(w) for name in names}
    polys = factor_polynomials(spec, design.Kp, design.Kd, design.wc, load_pair(load))
    f = array_factors(spec, polys, w, load)
    return {name: np.asarray(map_formula(name)(f), dtype=complex) for name in names}


def delay_factor(spec: LoopSpec, s: np.ndarray) -> np.ndarray | None:
    """``e^{-sT}`` at the points ``s`` (``None`` without a loop delay)."""
    return np.exp(-spec.delay * s) if spec.delay > 0.0 else None


def frequency_responses(
    spec: LoopSpec, name: str, design: Design, omega: np.ndarray, loads: Sequence[Load]
) -> np.ndarray:
    """One map over several loads, shape ``(n_loads, n_omega)``."""
    return np.stack([frequency_response(spec, name, design, omega, ld) for ld in loads])


def dc_value(spec: LoopSpec, name: str, design: Design, load: Load | None = None) -> float:
    """Exact value of a map at ``s = 0`` as a limit (0, finite or +-inf).

    For a free load the plant, ``1 - Q`` and ``D`` all vanish at the origin;
    the limit is taken on leading terms, never as 0/0.
    """
    return dc_values(spec, (name,), design, load)[name]


def dc_values(spec: LoopSpec, names: Sequence[str], design: Design,
              load: Load | None = None) -> dict[str, float]:
    """:func:`dc_value` of several maps, by name, from one assembly of the leading terms."""
    formulas = {name: map_formula(name) for name in names}
    f = build_factors(spec, Leading.ratio, design.Kp, design.Kd, design.wc, load_pair(load))
    return {name: float(Leading.lift(fn(f)).limit()) for name, fn in formulas.items()}
