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
  ``tau_m -> tau_dot -> u_c -> u -> tau_m`` is a loop with no dynamics.
  :func:`control.interconnect` does not resolve it (its linearisation raises
  ``RuntimeError: algebraic loop detected``), so the diagram is interconnected
  with the PD's rate input cut open and closed afterwards, exactly, by a
  linear fractional transformation with a unit gain (:meth:`StateSpace.lft`).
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

from collections.abc import Callable, Sequence

import control as ct
import numpy as np

from .controller import Design
from .model import Actuator, Load
from .poly import polymul
from .responses import MAPS, LoopSpec
from .statespace import balance, channel_response, realise, state_space_response  # re-exported (__all__)

__all__ = [
    "CLOSED_LOOP_INPUTS",
    "realise",
    "state_space_response",
    "channel_response",
    "CLOSED_LOOP_OUTPUTS",
    "TRANSPARENCY_INPUTS",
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

#: Exogenous inputs and outputs of :func:`closed_loop`.
CLOSED_LOOP_INPUTS = ("r", "d", "n", "n_dot")
CLOSED_LOOP_OUTPUTS = ("y", "u")
#: Exogenous inputs of :func:`transparency_loop`: imposed load velocity and acceleration.
TRANSPARENCY_INPUTS = ("q_l_dot", "q_l_ddot")

_RATE_IN = "ydot_m_in"  # the PD's rate input while the algebraic loop is cut open


def actuator_block(act: Actuator, *, load_input: bool = True) -> ct.StateSpace:
    """Actuator ``tau = torque_num/den tau_m + velocity_num/den v_l`` with its exact rate.

    Parameters
    ----------
    act : Actuator
        Actuator polynomials (torque [N m] per motor torque [N m] and per load
        velocity [rad/s]).
    load_input : bool
        With ``False`` the load is locked (``v_l = 0``) and the only input is ``tau_m``.

    Returns
    -------
    control.StateSpace
        Inputs ``tau_m [N m], v_l [rad/s], v_l_dot [rad/s^2]`` (or ``tau_m``),
        outputs ``tau [N m], tau_dot [N m/s]``; order ``deg den``.
    """
    if load_input:
        return realise(
            [act.torque_num, act.velocity_num], act.den, ["tau_m", "v_l"], "tau",
            rate_output="tau_dot", rate_inputs=[None, "v_l_dot"], name="actuator",
        )
    return realise(
        [act.torque_num], act.den, ["tau_m"], "tau",
        rate_output="tau_dot", rate_inputs=[None], name="actuator",
    )


def load_block(load: Load) -> ct.StateSpace:
    """Load ``v_l = tau / (I_l s + d_l)`` with its acceleration ``v_l_dot`` as a second output.

    Input ``tau`` [N m]; outputs ``v_l`` [rad/s] and ``v_l_dot`` [rad/s^2]; one state.
    """
    return realise(
        [[1.0]], [load.I_l, load.d_l], ["tau"], "v_l",
        rate_output="v_l_dot", rate_inputs=[None], name="load",
    )


def dob_block(spec: LoopSpec, wc: float) -> ct.StateSpace:
    """Disturbance observer ``dhat = Q P_n^-1 y_m - Q u`` as one block.

    Common denominator ``den(Q) num(P_n)``, so the order is the filter order plus
    ``deg num(P_n)``. Inputs ``y_m, u`` [N m], output ``dhat`` [N m]; ``wc`` in rad/s.
    """
    if not spec.filt.active:  # PD only: dhat = 0
        return ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2)),
                     inputs=["y_m", "u"], outputs=["dhat"], name="dob")
    nq, dq = spec.filt.num(wc), spec.filt.den(wc)
    nn, dn = spec.nominal.torque_num, spec.nominal.den
    return realise(
        [polymul(nq, dn), [-c for c in polymul(nq, nn)]], polymul(dq, nn),
        ["y_m", "u"], "dhat", name="dob",
    )


def pd_block(spec: LoopSpec, design: Design, rate_input: str = "ydot_m") -> ct.StateSpace:
    """Feedforward + PD as static gains: ``u_c = (lambda + K_p) r - K_p y_m - K_d ydot_m``.

    Inputs ``r, y_m`` [N m] and ``rate_input`` [N m/s], output ``u_c`` [N m].
    """
    gains = [[spec.lam + design.Kp, -design.Kp, -design.Kd]]
    return ct.ss(
        np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)), gains,
        inputs=["r", "y_m", rate_input], outputs=["u_c"], name="pd",
    )


def _controller_blocks(spec: LoopSpec, design: Design) -> list[ct.StateSpace]:
    """PD (rate input cut open), DOB and the controller's summing junctions."""
    return [
        pd_block(spec, design, rate_input=_RATE_IN),
        dob_block(spec, design.wc),
        ct.summing_junction(["u_c", "-dhat"], "u", name="u_sum"),
        ct.summing_junction(["tau", "n"], "y_m", name="y_sum"),
        ct.summing_junction(["tau_dot", "n_dot"], "ydot_m", name="ydot_sum"),
    ]


#: order of the Pade approximation of the loop delay: its phase error at omega T = 1 is ~1e-18
PADE_ORDER = 8


def delay_block(spec: LoopSpec, inp: str, out: str) -> list[ct.StateSpace]:
    """The loop delay ``e^{-sT}`` from ``inp`` to ``out`` as a Pade block ([] without delay).

    The exact metrics use the factor ``e^{-j omega T}``; this route is the independent check.
    """
    if spec.delay <= 0.0:
        return [ct.summing_junction([inp], out, name="delay")]
    # Pade of the unit delay, then time-scaled (s -> s T): for T = 0.1 ms the coefficients of
    # pade(T, 8) span 1 ... 1e40 and the balancing of their companion form overflows
    num, den = ct.pade(1.0, PADE_ORDER)
    unit = realise([list(num)], list(den), [inp], out, name="delay")
    return [ct.ss(unit.A / spec.delay, unit.B / spec.delay, unit.C, unit.D, inputs=unit.input_labels,
                  outputs=unit.output_labels, name="delay")]


def _plant_blocks(spec: LoopSpec, load: Load | None) -> list[ct.StateSpace]:
    """Loaded actuator + load, or the nominal actuator with the load locked."""
    if load is None:
        return [actuator_block(spec.nominal, load_input=False)]
    return [actuator_block(spec.actuator), load_block(load)]


def _close_rate_loop(
    blocks: list[ct.StateSpace],
    inputs: Sequence[str],
    inplist: Sequence[str],
    outputs: Sequence[str],
    outlist: Sequence[str],
    ignore: Sequence[str] = (),
) -> ct.StateSpace:
    """Interconnect with the PD's rate input cut open, then close it exactly by an LFT."""
    opened = ct.interconnect(
        blocks,
        inplist=[*inplist, f"pd.{_RATE_IN}"],
        inputs=[*inputs, _RATE_IN],
        outlist=[*outlist, "ydot_sum.ydot_m"],
        outputs=[*outputs, "ydot_m"],
        ignore_inputs=list(ignore),
    )
    closed = opened.lft(ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]]), 1, 1)
    A, B, C, D = balance(closed.A, closed.B, closed.C, closed.D)
    return ct.ss(A, B, C, D, inputs=list(inputs), outputs=list(outputs))


def closed_loop(spec: LoopSpec, design: Design, load: Load | None = None) -> ct.StateSpace:
    """The closed torque loop from its block diagram.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    design : Design
        Tunables.
    load : Load or None
        Load scenario; ``None`` gives the nominal loop (``spec.nominal``, load locked).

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
    blocks = [
        *_plant_blocks(spec, load),
        *_controller_blocks(spec, design),
        ct.summing_junction(["u", "d"], "tau_cmd", name="tau_m_sum"),
        *delay_block(spec, "tau_cmd", "tau_m"),
    ]
    return _close_rate_loop(
        blocks,
        inputs=CLOSED_LOOP_INPUTS,
        inplist=["pd.r", "tau_m_sum.d", "y_sum.n", "ydot_sum.n_dot"],
        outputs=CLOSED_LOOP_OUTPUTS,
        outlist=["actuator.tau", "u_sum.u"],
    )


def transparency_loop(spec: LoopSpec, design: Design, *, nominal: bool = False) -> ct.StateSpace:
    """The loop with the load motion imposed (no load block), for ``H_qly``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure; the plant is ``spec.actuator`` (``spec.nominal`` if ``nominal``).
    design : Design
        Tunables.
    nominal : bool
        Use the nominal actuator as the plant.

    Returns
    -------
    control.StateSpace
        Inputs ``q_l_dot`` [rad/s] and ``q_l_ddot`` [rad/s^2], output ``y`` [N m];
        ``H_qly(jw) = jw G_{y,q_l_dot}(jw) + (jw)^2 G_{y,q_l_ddot}(jw)``.
    """
    act = spec.nominal if nominal else spec.actuator
    blocks = [
        actuator_block(act),
        *_controller_blocks(spec, design),
        ct.summing_junction(["u"], "tau_cmd", name="tau_m_sum"),
        *delay_block(spec, "tau_cmd", "tau_m"),
    ]
    return _close_rate_loop(
        blocks,
        inputs=TRANSPARENCY_INPUTS,
        inplist=["actuator.v_l", "actuator.v_l_dot"],
        outputs=["y"],
        outlist=["actuator.tau"],
        ignore=["pd.r", "y_sum.n", "ydot_sum.n_dot"],
    )


def loop_gain_system(spec: LoopSpec, design: Design, load: Load | None = None) -> ct.StateSpace:
    """Loop gain ``L`` broken at the plant input, from the opened block diagram.

    A signal ``tau_m`` [N m] is injected at the plant input and minus the
    controller output comes back: ``L = -u / tau_m = P (C + Q P_n^-1) / (1 - Q)``,
    so ``1 + L = D / (1 - Q)``. With the plant input exogenous there is no
    algebraic loop; the rate input is still closed by the same LFT.

    Returns
    -------
    control.StateSpace
        Input ``tau_m``, output ``u_return = -u`` [N m].
    """
    blocks = [*_plant_blocks(spec, load), *_controller_blocks(spec, design),
              *delay_block(spec, "u", "u_delayed")]
    sys = _close_rate_loop(
        blocks,
        inputs=["tau_m"],
        inplist=["actuator.tau_m"],
        outputs=["u"],
        outlist=["delay.u_delayed"],
        ignore=["pd.r", "y_sum.n", "ydot_sum.n_dot"],
    )
    return ct.ss(sys.A, sys.B, -sys.C, -sys.D, inputs=["tau_m"], outputs=["u_return"])


def map_response(
    spec: LoopSpec, name: str, design: Design, omega: np.ndarray, load: Load | None = None
) -> np.ndarray:
    """Frequency response of one map from the python-control systems, shape ``(n_omega,)``.

    Parameters
    ----------
    spec : LoopSpec
        Loop structure.
    name : str
        One of :data:`seaopt.loop.responses.MAPS`.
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
    spec: LoopSpec, name: str, design: Design, load: Load | None = None
) -> Callable[[np.ndarray], np.ndarray]:
    """``omega -> H(j omega)`` from the python-control systems, built once (see :func:`map_response`)."""
    if name not in MAPS:
        raise ValueError(f"unknown map {name!r}; choose one of {', '.join(MAPS)}")
    if name == "H_qly":
        tl = transparency_loop(spec, design, nominal=load is None)

        def qly(omega: np.ndarray) -> np.ndarray:
            w = np.atleast_1d(np.asarray(omega, dtype=float))
            s = 1j * w
            velocity, acceleration = (channel_response(tl, "y", i, w) for i in ("q_l_dot", "q_l_ddot"))
            return s * velocity + s * s * acceleration

        return qly
    if name in ("L", "S", "T"):
        lg = loop_gain_system(spec, design, load)
        if name == "L":
            return lambda omega: channel_response(lg, "u_return", "tau_m", omega)
        # the loop gain of the opened diagram, closed here: 1 / (1 + L) and L / (1 + L)
        sens = ct.feedback(ct.ss([], [], [], [[1.0]]), lg)
        comp = ct.feedback(lg, ct.ss([], [], [], [[1.0]]))
        sys = sens if name == "S" else comp
        return lambda omega: channel_response(sys, sys.output_labels[0], sys.input_labels[0], omega)
    cl = closed_loop(spec, design, load)
    if name in ("H_ny", "H_nu"):
        out = "y" if name == "H_ny" else "u"

        def noise(omega: np.ndarray) -> np.ndarray:
            w = np.atleast_1d(np.asarray(omega, dtype=float))
            s = 1j * w
            return channel_response(cl, out, "n", w) + s * channel_response(cl, out, "n_dot", w)

        return noise
    out, inp = {"H_ry": ("y", "r"), "H_dy": ("y", "d"), "H_ru": ("u", "r")}[name]
    return lambda omega: channel_response(cl, out, inp, omega)


def closed_loop_poles(spec: LoopSpec, design: Design, load: Load | None = None) -> np.ndarray:
    """Eigenvalues of the interconnection's ``A`` matrix [rad/s].

    Every block is minimal, so their number equals the degree of
    :func:`seaopt.loop.characteristic.characteristic_polynomial`. For a free load one
    of them is at the origin (the DOB integrator cancels the load's zero).
    """
    return np.linalg.eigvals(closed_loop(spec, design, load).A)
