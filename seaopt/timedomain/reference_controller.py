"""The continuous PD + DOB controller every discretisation approximates, with its derivative roll-off.

The controller (docs/formulation.md section 2) is the two-input, one-output map

    u = [ (lambda + K_p) r - (C + Q P_n^-1) y_m ] / (1 - Q)

from the reference ``r`` and the measured torque ``y_m`` [N m] to the motor torque command
``u`` [N m] (frequencies in rad/s).

*Derivative roll-off.* ``C = K_p + K_d s`` is improper, so the continuous reference for every
discretisation is ``C(s) = K_p + K_d s / (1 + s / omega_d)``. The default ``omega_d = 2 / Ts``
(8000 rad/s at the default 4 kHz) lies well above the loop's crossover (~1000 rad/s for the
designs here) and below the Nyquist frequency ``pi / Ts`` (0.64 of it), and with it the Tustin
image of the filtered derivative is exactly the backward difference ``K_d (1 - z^-1) / Ts`` one
would code by hand; its phase lag at 1000 rad/s (7.1 deg) equals the half-sample delay every
discrete derivative has. With ``K_d = 0`` there is no roll-off (it would cancel). ZOH suits it
badly: it keeps the step response of ``s / (1 + s / omega_d)``, which scales the low-frequency
derivative gain by ``a / (1 - e^-a)`` = 2.31 at ``a = omega_d Ts = 2``.

With the DOB, ``1 - Q`` vanishes at ``s = 0``: the polynomials keep an exact zero constant term
(the integrator), which :func:`seaopt.timedomain.discretize.discretize` maps to ``z = 1``. With
``Q = 0`` (no DOB) the model ``P_n`` cancels from the formula and is left out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..loop.controller import Design
from ..loop.poly import Coeffs, polyadd, polymul, polyscale, real_coeffs
from ..loop.responses import LoopSpec

__all__ = ["CHANNELS", "default_omega_d", "is_real_number", "check_frequency", "controller_tf",
           "controller_response", "origin_roots"]

#: Controller inputs, in the order of the rows of every response array.
CHANNELS = ("r", "y_m")


def default_omega_d(Ts: float) -> float:
    """Default derivative roll-off ``omega_d = 2 / Ts`` [rad/s] for the sample time ``Ts`` [s]."""
    return 2.0 / Ts


def is_real_number(x: Any) -> bool:
    """``x`` is an int or float (numpy's included), not a bool."""
    return isinstance(x, (int, float, np.floating, np.integer)) and not isinstance(x, bool)


def check_frequency(name: str, value: Any, upper: float | None = None) -> float:
    """``value`` as a positive, finite frequency [rad/s] below ``upper`` (if given).

    Raises
    ------
    ValidationError
        Naming ``simulation.<name>``.
    """
    if not is_real_number(value) or not math.isfinite(value) or value <= 0:
        raise ValidationError(
            f"`simulation.{name}` must be a positive, finite frequency (rad/s), got {value!r}"
        )
    if upper is not None and value >= upper:
        raise ValidationError(f"`simulation.{name}` must be < pi / Ts = {upper:.6g} rad/s, got {value!r}")
    return float(value)


def _pd_polys(design: Design, omega_d: float) -> tuple[Coeffs, Coeffs]:
    """Numerator and denominator of ``C = K_p + K_d s / (1 + s / omega_d)``."""
    if not is_real_number(omega_d) or not omega_d > 0:  # math.inf allowed: the ideal derivative
        raise ValidationError(f"`simulation.omega_d` must be a positive frequency (rad/s), got {omega_d!r}")
    if design.Kd == 0.0:
        return [design.Kp], [1.0]
    if math.isinf(omega_d):
        return [design.Kd, design.Kp], [1.0]
    roll = [1.0 / omega_d, 1.0]
    return polyadd(polyscale(roll, design.Kp), [design.Kd, 0.0]), roll


def controller_tf(
    spec: LoopSpec, design: Design, omega_d: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous controller ``u = (num_r r + num_y y_m) / den`` as polynomials in ``s``.

    Over the common denominator ``den = C_d P_n,num (1 - Q)_num``::

        num_r = (lambda + K_p) Q_den C_d P_n,num
        num_y = -(C_n Q_den P_n,num + Q_num P_n,den C_d)

    with ``C = C_n / C_d``; without a DOB (``Q = 0``) ``P_n`` is replaced by 1.

    Parameters
    ----------
    spec, design : LoopSpec, Design
        Loop structure (``spec.nominal`` is ``P_n``, ``spec.filt`` is ``Q``) and tunables
        ``K_p`` [-], ``K_d`` [s], ``w_c`` [rad/s].
    omega_d : float
        Derivative roll-off [rad/s], > 0; ``math.inf`` for the ideal (improper) derivative.

    Returns
    -------
    num_r, num_y, den : numpy.ndarray
        Coefficients, highest power first, padded with leading zeros to one length
        (``deg(den) + 1`` unless improper), scaled so that ``den`` is monic; with the DOB,
        ``den[-1]`` is exactly 0 (the integrator).

    Examples
    --------
    >>> from seaopt.loop.controller import NO_DOB
    >>> from seaopt.loop.model import TABLE1, lumped_actuator
    >>> act = lumped_actuator(TABLE1)
    >>> nr, ny, d = controller_tf(LoopSpec(act, act, NO_DOB), Design(Kp=2.0, Kd=0.01, wc=1.0), 1e3)
    >>> nr.tolist(), ny.tolist(), d.tolist()
    ([3.0, 3000.0], [-12.0, -2000.0], [1.0, 1000.0])
    """
    filt, nom = spec.filt, spec.nominal
    c_num, c_den = _pd_polys(design, omega_d)
    pn, pd = (nom.torque_num, nom.den) if filt.active else ([1.0], [1.0])
    qn, qd, sq = filt.num(design.wc), filt.den(design.wc), filt.complement_num(design.wc)
    den = real_coeffs(polymul(c_den, pn, sq))
    num_r = polymul([spec.lam + design.Kp], qd, c_den, pn)
    num_y = polyscale(polyadd(polymul(c_num, qd, pn), polymul(qn, pd, c_den)), -1.0)
    nums = [real_coeffs(n) for n in (num_r, num_y)]
    width = max(len(den), *(len(n) for n in nums))
    padded = [np.concatenate([np.zeros(width - len(p)), p]) / den[0] for p in (*nums, den)]
    return padded[0], padded[1], padded[2]


def controller_response(spec: LoopSpec, design: Design, omega: np.ndarray, omega_d: float) -> np.ndarray:
    """Continuous controller at ``s = j omega`` [rad/s], shape ``(2, n_omega)``: ``u/r``, ``u/y_m``.

    ``spec``, ``design`` and the roll-off ``omega_d`` [rad/s] as in :func:`controller_tf`.
    """
    s = 1j * np.asarray(omega, dtype=float)
    num_r, num_y, den = controller_tf(spec, design, omega_d)
    d = np.polyval(den, s)
    return np.vstack([np.polyval(num_r, s) / d, np.polyval(num_y, s) / d])


def origin_roots(p: np.ndarray) -> int:
    """Multiplicity of the exact root ``s = 0`` of ``p`` (highest power first): its trailing exact zeros."""
    nz = np.flatnonzero(p)
    return int(len(p) - 1 - nz[-1]) if nz.size else 0
