"""Coulomb friction of the simulated SEA: the implicit set-valued law, its ``tanh`` smoothing, none.

*Friction* acts on the motor velocity, ``d_cm`` from the plant (report: 3.54 N m), optionally on
the load (``load_coulomb``). ``"coulomb"`` (default) is the exact set-valued law solved
implicitly per substep (Moreau time stepping): the friction torque ``f``, held over the
substep, makes the end velocity zero if that needs ``|f| <= d_cm`` (stick) and is
``-d_cm sign`` otherwise (slip): ``f = clip(-v_free / g, -d_cm, d_cm)``, ``v_free`` the end
velocity without friction, ``g`` its gain from ``f``. No regularisation, unconditionally
stable, genuine stiction. Motor and load friction are coupled only through the springs
(coupling ratio ``g_ml g_lm / (g_mm g_ll)`` ~ 3e-7 for Table 1 at 4 kHz), so two
Gauss-Seidel sweeps solve the pair to rounding. ``"tanh"``: ``-d_cm tanh(v / v_eps)`` at the
substep's start (explicit; ``v_eps`` is checked against the stability limit
``d_cm g / v_eps <= 1``, :func:`check_tanh`). Friction is the simulation's only approximation,
first order in the substep.

Torques in N m, velocities in rad/s.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..errors import ValidationError
from .simulation_spec import SimulationSpec

__all__ = ["friction_torques", "clip", "check_tanh"]

_SWEEPS = 2  # Gauss-Seidel sweeps over the (motor, load) friction pair


def clip(v: Any, limit: Any) -> Any:
    """``v`` limited to ``[-limit, limit]`` (CasADi expressions)."""
    return ca.fmin(ca.fmax(v, -limit), limit)


def friction_torques(
    law: str, i_m: int, i_l: int, th: dict[str, ca.SX], x: ca.SX, x_free: ca.SX
) -> tuple[Any, Any]:
    """Motor and load friction torques [N m] held over a substep (module docstring).

    Parameters
    ----------
    law : {"coulomb", "tanh", "none"}
        Friction law.
    i_m, i_l : int
        Indices of the motor and load velocities in the plant state.
    th : dict of str to casadi.SX
        The update's parameters: ``scalars = [d_cm, d_cl, torque limit, v_eps]`` and the
        substep's input vectors ``b_tot`` (motor torque) and ``b_load`` (load torque).
    x, x_free : casadi.SX
        Plant state at the substep's start, and at its end without friction.
    """
    d_m, d_l, v_eps = th["scalars"][0], th["scalars"][1], th["scalars"][3]
    if law == "none":
        return 0.0, 0.0
    if law == "tanh":
        return -d_m * ca.tanh(x[i_m] / v_eps), -d_l * ca.tanh(x[i_l] / v_eps)
    b_m, b_l = th["b_tot"], th["b_load"]
    f_m, f_l = 0.0, 0.0
    for _ in range(_SWEEPS):
        f_m = clip(-(x_free[i_m] + b_l[i_m] * f_l) / b_m[i_m], d_m)
        f_l = clip(-(x_free[i_l] + b_m[i_l] * f_m) / b_l[i_l], d_l)
    return f_m, f_l


def check_tanh(spec: SimulationSpec, g_m: float, d_cm: float, d_cl: float, g_l: float) -> None:
    """The explicit ``tanh`` law is stable only if its slope times the substep gain stays below 1.

    Parameters
    ----------
    spec : SimulationSpec
        The run's settings (checked only for ``friction = "tanh"``).
    g_m, g_l : float
        Gains of the motor and load velocities from their friction torque over a substep [rad/(N m s)].
    d_cm, d_cl : float
        Motor and load Coulomb friction [N m].

    Raises
    ------
    ValidationError
        If ``spec.v_eps`` [rad/s] is below ``max(d_cm g_m, d_cl g_l)``.
    """
    need = max(d_cm * g_m, d_cl * g_l)
    if spec.friction == "tanh" and spec.v_eps < need:
        raise ValidationError(
            f"`simulation.v_eps` must be >= {need:.3g} rad/s for the explicit tanh friction at this Ts and "
            f"substeps (raise `simulation.substeps` or use friction = 'coulomb'), got {spec.v_eps!r}"
        )
