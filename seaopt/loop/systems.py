"""The closed-loop maps built from the block diagram itself, in python-control.

This is the independent route to every map of :mod:`seaopt.loop.responses`: no
closed-form formula is reused. Each block of the report's Fig. 4 is a minimal
state-space realisation (one common denominator, observable canonical form,
see :func:`realise`), and :func:`control.interconnect` wires them by signal
name:

==========  ==========================  =====================================
block       inputs                      outputs
==========  ==========================  =====================================
actuator    ``tau_m, v_l, v_l_dot``     ``tau, tau_dot``
load        ``tau``                     ``v_l, v_l_dot``
DOB         ``y_m, u``                  ``dhat = Q P_n^-1 y_m - Q u``
PD + ff     ``r, y_m, ydot_m``          ``u_c = (lambda + K_p) r - K_p y_m - K_d ydot_m``
junctions   ``u = u_c - dhat``, ``tau_m = u + d``, ``y_m = tau + n``, ``ydot_m = tau_dot + n_dot``
==========  ==========================  =====================================

Choices made here (all SI units, frequencies in rad/s):

- *Exact derivative outputs.* The PD's derivative term ``K_d s y_m`` would be
  an improper block. Instead the actuator also outputs
  ``tau_dot = C A x + C B u + D u_dot``, the exact time derivative of its
  output, so the derivative acts on a signal, not on a transfer function. The
  torque channel ``P_n`` is strictly proper; the load-velocity channel is
  biproper when ``d_gl > 0`` (the sensor damper passes load velocity straight
  to torque), so the actuator also takes the load *acceleration* ``v_l_dot``,
  which the load block supplies the same way.
- *Noise derivative.* For the same reason the noise enters twice: ``n`` at the
  measured torque and ``n_dot`` (its time derivative, an extra exogenous
  channel) at the measured torque rate. For a noise signal ``n`` the noise map
  is ``H_ny(jw) = G_{y,n}(jw) + jw G_{y,n_dot}(jw)``.
- *Imposed load motion.* ``H_qly`` has no load block: the load's velocity
  ``q_l_dot`` and acceleration ``q_l_ddot`` are exogenous inputs and
  ``H_qly(jw) = jw G_{y,q_l_dot}(jw) + (jw)^2 G_{y,q_l_ddot}(jw)`` (with
  ``d_gl > 0`` the map is improper, so no state-space system has it as one
  channel).
- *Algebraic loop.* With ``d_gl > 0`` and ``K_d > 0`` the path
  ``tau_m -> tau_dot -> u_c -> u -> tau_m`` is a loop with no dynamics, which
  :func:`control.interconnect` does not resolve (``RuntimeError: algebraic loop detected``).
  The diagram is therefore wired with the controller cut out and closed by a linear
  fractional transformation, which resolves it exactly (:mod:`seaopt.loop.diagram`).
- *Wired once.* That open diagram depends on the plant, the load and the delay only: a
  :class:`~seaopt.loop.diagram.Diagrams` keeps it, so each further design costs one LFT.
- *Nominal loop.* ``load=None`` means the loop around ``spec.nominal`` with
  the load locked (``v_l = 0``, no load block, ``P = P_n``); for ``H_qly``
  it means the nominal actuator with imposed load motion.
- *Loop gain.* ``L`` is the diagram opened at the plant input: a signal is
  injected at ``tau_m`` and minus the controller output ``u`` is read, so
  ``1 + L = D / (1 - Q)``.
- *Scaling.* Every block and every interconnection is balanced by an exact
  power-of-two diagonal state scaling (no rounding, same transfer function).
  The raw interconnection of companion blocks is badly scaled (``||A||``
  ~ 4e8, condition ~ 2e12 with a 3rd-order binomial ``Q``), and evaluating
  ``(jw I - A)^-1 B`` on it lost up to 14 digits at 0.1 rad/s; balanced, the
  maps agree with the closed forms to ~1e-11 (``H_qly``, which vanishes like
  ``s^2`` at the origin, to ~1e-10) on 0.1 ... 1e5 rad/s.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np

from .controller import Design
from .diagram import (  # re-exported (__all__)
    CLOSED_LOOP_INPUTS,
    CLOSED_LOOP_OUTPUTS,
    PADE_ORDER,
    TRANSPARENCY_INPUTS,
    Diagrams,
    actuator_block,
    dob_block,
    load_block,
    pd_block,
)
from .maps import MAPS
from .model import Load
from .responses import LoopSpec
from .statespace import (  # re-exported (__all__)
    channel_response,
    modal_response,
    realise,
    state_space_response,
)

__all__ = [
    "CLOSED_LOOP_INPUTS",
    "CLOSED_LOOP_OUTPUTS",
    "TRANSPARENCY_INPUTS",
    "PADE_ORDER",
    "realise",
    "state_space_response",
    "channel_response",
    "modal_response",
    "actuator_block",
    "load_block",
    "dob_block",
    "pd_block",
    "closed_loop",
    "transparency_loop",
    "loop_gain_system",
    "map_response",
    "map_response_function",
    "closed_loop_poles",
]


def _kept(diagrams: Diagrams | None) -> Diagrams:
    """``diagrams``, or a new store for one call (an empty store is falsy: test for ``None``)."""
    return Diagrams() if diagrams is None else diagrams


def closed_loop(spec: LoopSpec, design: Design, load: Load | None = None,
                diagrams: Diagrams | None = None) -> ct.StateSpace:
    """The closed torque loop from its block diagram.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    design : Design
        Tunables.
    load : Load or None
        Load scenario; ``None`` gives the nominal loop (``spec.nominal``, load locked).
    diagrams : Diagrams, optional
        Where the open diagram is kept between designs (default: wired for this call only).

    Returns
    -------
    control.StateSpace
        Inputs ``r, d, n`` [N m] and ``n_dot`` [N m/s]; outputs ``y`` (the
        transmitted torque) and ``u`` (the plant input command) [N m].

    Examples
    --------
    >>> from seaopt.loop.controller import BUTTERWORTH2, Design
    >>> from seaopt.loop.model import TABLE1, Load, lumped_actuator
    >>> act = lumped_actuator(TABLE1)
    >>> sys = closed_loop(LoopSpec(act, act, BUTTERWORTH2), Design(Kp=3, Kd=0.019, wc=105.4),
    ...                   Load(I_l=0.04))
    >>> sys.nstates, sys.input_labels, sys.output_labels
    (7, ['r', 'd', 'n', 'n_dot'], ['y', 'u'])
    """
    return _kept(diagrams).closed("closed_loop", spec, load, design)


def transparency_loop(spec: LoopSpec, design: Design, *, nominal: bool = False,
                      diagrams: Diagrams | None = None) -> ct.StateSpace:
    """The loop with the load motion imposed (no load block), for ``H_qly``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure; the plant is ``spec.actuator`` (``spec.nominal`` if ``nominal``).
    design : Design
        Tunables.
    nominal : bool
        Use the nominal actuator as the plant.
    diagrams : Diagrams, optional
        As in :func:`closed_loop`.

    Returns
    -------
    control.StateSpace
        Inputs ``q_l_dot`` [rad/s] and ``q_l_ddot`` [rad/s^2], output ``y`` [N m];
        ``H_qly(jw) = jw G_{y,q_l_dot}(jw) + (jw)^2 G_{y,q_l_ddot}(jw)``.
    """
    return _kept(diagrams).closed("transparency", spec, None, design, nominal)


def loop_gain_system(spec: LoopSpec, design: Design, load: Load | None = None,
                     diagrams: Diagrams | None = None) -> ct.StateSpace:
    """Loop gain ``L`` broken at the plant input, from the opened block diagram.

    A signal ``tau_m`` [N m] is injected at the plant input and minus the
    controller output comes back: ``L = -u / tau_m = P (C + Q P_n^-1) / (1 - Q)``,
    so ``1 + L = D / (1 - Q)``. ``diagrams`` as in :func:`closed_loop`.

    Returns
    -------
    control.StateSpace
        Input ``tau_m``, output ``u_return = -u`` [N m].
    """
    return _kept(diagrams).closed("loop_gain", spec, load, design)


def map_response(
    spec: LoopSpec, name: str, design: Design, omega: np.ndarray, load: Load | None = None
) -> np.ndarray:
    """Frequency response of one map from the python-control systems, shape ``(n_omega,)``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    name : str
        One of :data:`seaopt.loop.maps.MAPS`.
    design : Design
        Tunables.
    omega : array_like
        Frequencies [rad/s], > 0.
    load : Load or None
        Load scenario; ``None`` gives the nominal map.

    Raises
    ------
    ValueError
        For an unknown map name.
    """
    return map_response_function(spec, name, design, load)(omega)


def map_response_function(
    spec: LoopSpec, name: str, design: Design, load: Load | None = None, diagrams: Diagrams | None = None,
    *, modal: bool = False,
) -> Callable[[np.ndarray], np.ndarray]:
    """``omega -> H(j omega)`` from the python-control systems, built once (see :func:`map_response`).

    ``diagrams``: as in :func:`closed_loop`. ``modal``: evaluate by :func:`modal_response` (fast,
    less accurate at low frequency: to locate a peak or crossing, never to report one).
    """
    solve = modal_response if modal else state_space_response
    if name not in MAPS:
        raise ValueError(f"unknown map {name!r}; choose one of {', '.join(MAPS)}")
    if name == "H_qly":
        tl = transparency_loop(spec, design, nominal=load is None, diagrams=diagrams)

        def qly(omega: np.ndarray) -> np.ndarray:
            s = _jw(omega)
            both = solve(tl, s)[:, 0, :]  # one solve for the two input columns
            return s * both[:, 0] + s * s * both[:, 1]

        return qly
    if name in ("L", "S", "T"):
        lg = loop_gain_system(spec, design, load, diagrams)
        if name == "L":
            return lambda omega: solve(lg, _jw(omega), ("u_return", "tau_m"))
        # the loop gain of the opened diagram, closed here: 1 / (1 + L) and L / (1 + L)
        sens = ct.feedback(ct.ss([], [], [], [[1.0]]), lg)
        comp = ct.feedback(lg, ct.ss([], [], [], [[1.0]]))
        sys = sens if name == "S" else comp
        return lambda omega: solve(sys, _jw(omega), (0, 0))
    cl = closed_loop(spec, design, load, diagrams)
    if name in ("H_ny", "H_nu"):
        out = "y" if name == "H_ny" else "u"

        row = cl.output_labels.index(out)
        n, n_dot = cl.input_labels.index("n"), cl.input_labels.index("n_dot")

        def noise(omega: np.ndarray) -> np.ndarray:
            s = _jw(omega)
            h = solve(cl, s)[:, row, :]  # one solve for both noise columns
            return h[:, n] + s * h[:, n_dot]

        return noise
    out, inp = {"H_ry": ("y", "r"), "H_dy": ("y", "d"), "H_ru": ("u", "r")}[name]
    return lambda omega: solve(cl, _jw(omega), (out, inp))


def _jw(omega: np.ndarray) -> np.ndarray:
    return 1j * np.atleast_1d(np.asarray(omega, dtype=float))


def closed_loop_poles(spec: LoopSpec, design: Design, load: Load | None = None,
                      diagrams: Diagrams | None = None) -> np.ndarray:
    """Eigenvalues of the interconnection's ``A`` matrix [rad/s].

    Every block is minimal, so their number equals the degree of
    :func:`seaopt.loop.characteristic.characteristic_polynomial`. For a free load one
    of them is at the origin (the DOB integrator cancels the load's zero).
    """
    return np.linalg.eigvals(closed_loop(spec, design, load, diagrams).A)
