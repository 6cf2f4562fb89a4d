"""The SEA's robust-performance problem for D-K iteration: weights, generalised plant, :func:`sea_dk`.

The generic iteration (K step, D step, stopping rule) is :func:`seaopt.robust.dk.dk_iteration`; this module
builds the problem it is run on for the series-elastic actuator and runs it (:func:`sea_dk`).

The SEA's generalised plant (report Figs. 12-14, :func:`sea_plant`)
    Inputs ``[w_Delta, r~, d~, n~, u]``, outputs ``[z_Delta, e, u_w, r, y_m]``, all torques in N m:
    ``r = W_s r~`` (reference), ``d = W_d d~`` (input disturbance, added to the command before the loop
    delay, as everywhere in seaopt), ``v = e^{-sT} (u + d)`` by a Pade approximation of order
    ``pade_order`` (the report's Fig. 13; for the default one-sample delay ``T = 0.25 ms`` at order 2
    the phase error is 0.04 deg at 3,000 rad/s and 0.5 deg at 6,000 rad/s), the load as a multiplicative
    uncertainty at the plant input ``y = P_n (v + W_I w_Delta)``, ``z_Delta = v``
    (``P = P_n (1 + W_I Delta)`` covers every loaded plant of the range when ``|W_I| >= |P / P_n - 1|``),
    ``y_m = y + W_n n~``, error ``e = W_e (y - W_f r)`` against the ideal model ``W_f`` (nominal closed
    loop of the PD controller ``K_p = 3``, ``K_d = 0.019``, no DOB), effort ``u_w = W_u u``.
    The controller ``u = K [r; y_m]`` is two-degree-of-freedom, as the PD + DOB is.
    Blocks ``[(1, 1), (3, 2)]``: the scalar load uncertainty and the performance block (``w = [r~, d~, n~]``
    returned from ``z = [e, u_w]``).

    ``W_u``: the report set it to 0 because "no controller could be found" with it. SB10AD needs ``D12`` of
    full column rank, i.e. a non-zero high-frequency effort weight, so the default is the constant
    ``W_u = 1e-3`` (a 60 dB-down penalty that leaves the design practically unweighted, as the report's);
    raise it to limit the effort.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np

from ..errors import ValidationError
from ..loop.model import (
    SEAParams,
    check_nonnegative,
    check_positive,
    lumped_actuator,
)
from ..loop.systems import realise
from ..references import PREVIOUS_DESIGN
from .dk import DKResult, dk_iteration
from .uncertainty import fit_multiplicative_weight, parametric_lft

__all__ = ["DKWeights", "SEA_BLOCKS", "ideal_model", "load_uncertainty_weight", "sea_plant", "sea_dk"]


#: Uncertainty structure of :func:`sea_plant`: scalar load uncertainty, then the performance block.
SEA_BLOCKS: tuple[tuple[int, int], ...] = ((1, 1), (3, 2))


def _lead_lag(gain: float, omega_z: float, omega_p: float) -> ct.StateSpace:
    """``gain (s / omega_z + 1) / (s / omega_p + 1)``; ``omega_z = omega_p`` gives the constant."""
    if omega_z == omega_p:
        return ct.ss([], [], [], [[gain]])
    return ct.ss(ct.tf([gain / omega_z, gain], [1.0 / omega_p, 1.0]))


@dataclass(frozen=True, kw_only=True)
class DKWeights:
    """Weights of the SEA's robust-performance problem (module docstring), each ``k (s/w_z + 1)/(s/w_p + 1)``.

    Parameters
    ----------
    ws : float
        Reference weight ``W_s`` [-] (constant: the report's reference "does not vary with frequency").
    wd : float
        Input-disturbance weight ``W_d`` [-] (constant).
    wn, wn_zero, wn_pole : float
        Noise weight ``W_n``: low-frequency gain [-], rising from ``wn_zero`` to ``wn_pole`` [rad/s] by
        their ratio ("noise is usually higher at higher frequencies").
    we, we_low, we_high : float
        Error weight ``W_e = we (s / (s + we_low)) (we_high / (s + we_high))``: in-band gain [-] (the inverse
        of the allowed tracking error relative to the reference) between ``we_low`` and ``we_high``
        [rad/s]. It vanishes at DC on purpose: a free load cannot hold a steady torque (``P(0) = 0``,
        docs/formulation.md section 1), so no controller meets a DC error bound on every load, and the
        multiplicative cover has ``|W_I(0)| >= 1``.
    wu : float
        Effort weight ``W_u`` [-], > 0 (constant; SB10AD needs it, see the module docstring).
    kp, kd : float
        PD gains of the ideal model ``W_f`` [-], [s] (report: 3 and 0.019).
    delay_s : float
        Loop delay ``T`` [s], >= 0 (default one sample at 4 kHz).
    pade_order : int
        Order of its Pade approximation, 1 ... 10.
    """

    ws: float = 1.0
    wd: float = 0.5
    wn: float = 0.01
    wn_zero: float = 1e3
    wn_pole: float = 1e4
    we: float = 5.0
    we_low: float = 2.0
    we_high: float = 200.0
    wu: float = 1e-3
    kp: float = PREVIOUS_DESIGN.Kp
    kd: float = PREVIOUS_DESIGN.Kd
    delay_s: float = 2.5e-4
    pade_order: int = 2

    def __post_init__(self) -> None:
        for name in ("ws", "wd", "wn", "wn_zero", "wn_pole", "we", "we_low", "we_high", "wu"):
            check_positive("dk.weights", name, getattr(self, name), "rad/s" if "_" in name else "-")
        check_nonnegative("dk.weights", "kp", self.kp, "-")
        check_nonnegative("dk.weights", "kd", self.kd, "s")
        check_nonnegative("dk.weights", "delay_s", self.delay_s, "s")
        if self.we_high <= self.we_low:
            raise ValidationError(f"`dk.weights.we_high` must be > we_low = {self.we_low!r} rad/s, "
                                  f"got {self.we_high!r}")
        n = self.pade_order
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10:
            raise ValidationError(f"`dk.weights.pade_order` must be an integer in [1, 10], got {n!r}")


def ideal_model(plant: SEAParams, kp: float, kd: float) -> ct.StateSpace:
    """``W_f = (lambda + K_p) P_n / (1 + P_n (K_p + K_d s))``: the nominal PD closed loop, load locked."""
    act = lumped_actuator(plant)
    lam = act.den[-1] / act.torque_num[-1]
    num = np.polymul([lam + kp], act.torque_num)
    den = np.polyadd(act.den, np.polymul(act.torque_num, [kd, kp]))
    return realise([list(num)], list(den), ["r"], "y_f")


def load_uncertainty_weight(plant: SEAParams) -> ct.StateSpace:
    """``W_I`` of :func:`seaopt.robust.uncertainty.fit_multiplicative_weight` (loads 0.04-10 kg m^2)."""
    return ct.ss(fit_multiplicative_weight(lumped_actuator(plant)).tf())


Uncertainty = Literal["cover", "lft"]


def _load_blocks(plant: SEAParams, uncertainty: Uncertainty, wi: ct.StateSpace | None) -> list[ct.StateSpace]:
    """``v, w_Delta -> y, z_Delta`` for the complex cover or the parametric LFT (module docstring)."""
    act = lumped_actuator(plant)
    if uncertainty == "cover":
        wi = load_uncertainty_weight(plant) if wi is None else wi
        return [ct.ss(wi, inputs="w_Delta", outputs="w_i", name="WI"),
                realise([list(act.torque_num)], list(act.den), ["z_Delta"], "y", name="Pn"),
                ct.summing_junction(["v", "w_i"], "z_Delta", name="unc_sum")]
    lft = parametric_lft(act)
    # d_l = 0: M21 = M22 M11, so z_Delta = v + M11 w_Delta and y = M22 z_Delta (one realisation of each)
    (n11, d11), (n22, d22) = lft.m11, lft.m22
    return [realise([list(n11)], list(d11), ["w_Delta"], "w_i", name="M11"),
            realise([list(n22)], list(d22), ["z_Delta"], "y", name="M22"),
            ct.summing_junction(["v", "w_i"], "z_Delta", name="unc_sum")]


def sea_plant(plant: SEAParams, weights: DKWeights = DKWeights(), *, uncertainty: Uncertainty = "lft",
              uncertainty_weight: ct.StateSpace | None = None) -> ct.StateSpace:
    """Generalised plant of the SEA's robust-performance problem (module docstring for the signals).

    Parameters
    ----------
    plant : SEAParams
        Actuator parameters.
    weights : DKWeights
        Weights, ideal-model gains, loop delay and Pade order.
    uncertainty : {"cover", "lft"}
        ``"cover"``: ``y = P_n (v + W_I w_Delta)`` around the load-locked ``P_n``; ``"lft"``: the
        exact
        LFT of :func:`seaopt.robust.uncertainty.parametric_lft` in ``1 / I_l`` around the harmonic-mean
        free load,
        its real scalar treated as complex (conservative, far less than the cover). Needs ``d_l = 0``.
    uncertainty_weight : control.StateSpace, optional
        ``W_I`` of the cover (SISO, stable, minimum phase); default :func:`load_uncertainty_weight`.

    Returns
    -------
    control.StateSpace
        Inputs ``w_Delta, r_in, d_in, n_in, u``; outputs ``z_Delta, e, u_w, r, y_m``.
    """
    if uncertainty not in ("cover", "lft"):
        raise ValidationError(f"`dk.uncertainty` must be 'cover' or 'lft', got {uncertainty!r}")
    num, den = ct.pade(weights.delay_s, weights.pade_order) if weights.delay_s > 0 else ([1.0], [1.0])
    W = weights
    We = ct.tf([W.we * W.we_high, 0.0], np.polymul([1.0, W.we_low], [1.0, W.we_high]))
    blocks = [
        ct.ss(_lead_lag(W.ws, 1.0, 1.0), inputs="r_in", outputs="r", name="Ws"),
        ct.ss(_lead_lag(W.wd, 1.0, 1.0), inputs="d_in", outputs="d", name="Wd"),
        ct.ss(_lead_lag(W.wn, W.wn_zero, W.wn_pole), inputs="n_in", outputs="n", name="Wn"),
        ct.ss(We, inputs="err", outputs="e", name="We"),
        ct.ss(_lead_lag(W.wu, 1.0, 1.0), inputs="u", outputs="u_w", name="Wu"),
        ct.ss(ct.tf(num, den), inputs="cmd", outputs="v", name="delay"),
        ct.ss(ideal_model(plant, W.kp, W.kd), inputs="r", outputs="y_f", name="Wf"),
        *_load_blocks(plant, uncertainty, uncertainty_weight),
        ct.summing_junction(["u", "d"], "cmd", name="cmd_sum"),
        ct.summing_junction(["y", "-y_f"], "err", name="err_sum"),
        ct.summing_junction(["y", "n"], "y_m", name="meas_sum"),
    ]
    names = ["w_Delta", "r_in", "d_in", "n_in", "u"]
    z_out = "v" if uncertainty == "cover" else "unc_sum.z_Delta"
    sys = ct.interconnect(blocks, inplist=names, inputs=names, outlist=[z_out, "e", "u_w", "r", "y_m"],
                          outputs=["z_Delta", "e", "u_w", "r", "y_m"])
    return ct.ss(sys)


def sea_dk(
    plant: SEAParams, weights: DKWeights = DKWeights(), *, uncertainty: Uncertainty = "lft",
    uncertainty_weight: ct.StateSpace | None = None, omega: np.ndarray | None = None, fit_order: int = 2,
    max_iter: int = 4, tol: float = 5e-3, reduce_to: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> DKResult:
    """D-K iteration on :func:`sea_plant` (blocks :data:`SEA_BLOCKS`, 2 measurements, 1 control).

    ``omega`` defaults to 1e-4 ... 1e5 rad/s, 25 points per decade: with the LFT, mu tends to
    ``|M11(0)| = kappa1 / kappa0 = 0.992`` at DC (a free load's torque cannot be controlled there), so the
    grid reaches down to where that limit is attained; the synthesis runs in units of 1,000 rad/s.
    ``progress`` (optional) receives the iteration's lines (:func:`seaopt.robust.dk.dk_iteration`).
    """
    P = sea_plant(plant, weights, uncertainty=uncertainty, uncertainty_weight=uncertainty_weight)
    w = np.logspace(-4, 5, 226) if omega is None else np.asarray(omega, dtype=float)
    return dk_iteration(P, SEA_BLOCKS, 2, 1, w, fit_order=fit_order, max_iter=max_iter, tol=tol,
                        omega_scale=1e3, reduce_to=reduce_to, progress=progress)
