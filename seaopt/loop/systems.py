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
from scipy.linalg import matrix_balance

from .controller import Design
from .model import Actuator, Load
from .poly import polymul, real_coeffs
from .responses import MAPS, LoopSpec

__all__ = [
    "CLOSED_LOOP_INPUTS",
    "CLOSED_LOOP_OUTPUTS",
    "TRANSPARENCY_INPUTS",
    "realise",
    "actuator_block",
    "load_block",
    "dob_block",
    "pd_block",
    "closed_loop",
    "transparency_loop",
    "loop_gain_system",
    "state_space_response",
    "channel_response",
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


def _observable_form(
    nums: Sequence[Sequence[float]], den: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Observable canonical form of ``[nums[0], nums[1], ...] / den`` (one output)."""
    d = real_coeffs(den)
    order = len(d) - 1
    a = d / d[0]
    B = np.zeros((order, len(nums)))
    D = np.zeros((1, len(nums)))
    for j, num in enumerate(nums):
        b = real_coeffs(num) / d[0]
        if len(b) > order + 1:
            raise ValueError(f"channel {j} is improper: numerator degree {len(b) - 1} > {order}")
        b = np.concatenate([np.zeros(order + 1 - len(b)), b])
        D[0, j] = b[0]
        B[:, j] = b[1:] - b[0] * a[1:]
    A = np.zeros((order, order))
    C = np.zeros((1, order))
    if order:
        A[:, 0] = -a[1:]
        A[: order - 1, 1:] = np.eye(order - 1)
        C[0, 0] = 1.0
    return A, B, C, D


def realise(
    nums: Sequence[Sequence[float]],
    den: Sequence[float],
    inputs: Sequence[str],
    output: str,
    *,
    rate_output: str | None = None,
    rate_inputs: Sequence[str | None] = (),
    name: str | None = None,
) -> ct.StateSpace:
    """Minimal realisation of a multi-input single-output system with one denominator.

    ``y = sum_j nums[j] / den * u_j`` in observable canonical form, balanced by
    an exact diagonal (power-of-two) state scaling. The realisation is minimal
    when ``den`` has no root shared by every numerator.

    Parameters
    ----------
    nums : sequence of coefficient sequences
        One numerator per input, highest power first; each of degree <= ``deg den``.
    den : sequence of float
        Common denominator, highest power first.
    inputs : sequence of str
        Input names, one per numerator.
    output : str
        Output name.
    rate_output : str, optional
        If given, add the exact time derivative ``ydot = C A x + C B u + D udot``
        as a second output.
    rate_inputs : sequence of str or None
        With ``rate_output``: for each input, the name of its time derivative,
        appended as an extra input feeding ``ydot`` through ``D``; ``None`` where
        the channel is strictly proper (``D = 0``) and no derivative is needed.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    ValueError
        If a channel is improper, or a channel marked strictly proper has
        direct feedthrough.

    Examples
    --------
    >>> sys = realise([[1.0]], [2.0, 4.0], ["u"], "y", rate_output="ydot", rate_inputs=[None])
    >>> np.round(sys(1j), 12).ravel().tolist()  # y = u / (2 s + 4) and ydot = s y at s = 1j
    [(0.2-0.1j), (0.1+0.2j)]
    """
    A, B, C, D = _balance(*_observable_form(nums, den))
    in_names, out_names = list(inputs), [output]
    if rate_output is not None:
        A, B, C, D, extra = _append_rate_output(A, B, C, D, rate_inputs)
        in_names += extra
        out_names.append(rate_output)
    return ct.ss(A, B, C, D, inputs=in_names, outputs=out_names, name=name)


def _balance(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact state scaling ``x = T z``, ``T`` diagonal with powers of two, balancing ``A``.

    No rounding error is introduced; the transfer function is unchanged (see
    the module docstring for why it matters).
    """
    if A.size == 0:
        return A, B, C, D
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    return A * scale[None, :] / scale[:, None], B / scale[:, None], C * scale[None, :], D


def _append_rate_output(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    rate_inputs: Sequence[str | None],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Add ``ydot = C A x + C B u + D udot`` as a second output (see :func:`realise`)."""
    if len(rate_inputs) != B.shape[1]:
        raise ValueError(f"need one rate-input name per input, got {list(rate_inputs)!r}")
    extra: list[str] = []
    D_rate = []
    for j, rate_name in enumerate(rate_inputs):
        if rate_name is None:
            if D[0, j] != 0.0:
                raise ValueError(f"channel {j} has direct feedthrough; name its derivative input")
            continue
        extra.append(rate_name)
        D_rate.append(D[0, j])
    k = len(extra)
    B2 = np.hstack([B, np.zeros((B.shape[0], k))])
    C2 = np.vstack([C, C @ A])
    D2 = np.block([[D, np.zeros((1, k))], [C @ B, np.asarray(D_rate).reshape(1, k)]])
    return A, B2, C2, D2, extra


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
    num, den = ct.pade(spec.delay, PADE_ORDER)
    return [realise([list(num)], list(den), [inp], out, name="delay")]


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
    A, B, C, D = _balance(closed.A, closed.B, closed.C, closed.D)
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


def state_space_response(
    sys: ct.StateSpace, s: np.ndarray, channel: tuple[int | str, int | str] | None = None
) -> np.ndarray:
    """Frequency response ``C (sI - A)^-1 B + D`` of ``sys`` at the complex points ``s``.

    One batched LU solve per point (python-control's ``sys(s)`` makes one slycot call per point),
    and with ``channel`` only for the one input column needed.

    Parameters
    ----------
    sys : control.StateSpace
        The system.
    s : numpy.ndarray
        Complex points [rad/s, or the system's normalised unit], shape ``(n_s,)``: ``1j * omega``
        for the frequency response at ``omega``, ``0`` for the DC gain.
    channel : (int or str, int or str), optional
        ``(output, input)`` by index or signal label: return that channel only.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_s, n_outputs, n_inputs)``; ``(n_s,)`` with ``channel``.

    Examples
    --------
    >>> sys = ct.ss([[-2.0]], [[1.0]], [[2.0]], [[0.0]], inputs="u", outputs="y")
    >>> state_space_response(sys, np.array([0.0, 2j]), channel=("y", "u")).round(6)
    array([1. +0.j , 0.5-0.5j])
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    if channel is not None:
        out, inp = channel
        i = sys.output_labels.index(out) if isinstance(out, str) else out
        j = sys.input_labels.index(inp) if isinstance(inp, str) else inp
        B, C, D = B[:, j : j + 1], C[i : i + 1], D[i : i + 1, j : j + 1]
    n = A.shape[0]
    if n == 0:
        h = np.broadcast_to(D.astype(complex), (s.size, *D.shape)).copy()
    else:
        M = s[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
        h = C @ np.linalg.solve(M, np.broadcast_to(B, (s.size, *B.shape))) + D
    return h[:, 0, 0] if channel is not None else h


def channel_response(sys: ct.StateSpace, out: str, inp: str, omega: np.ndarray) -> np.ndarray:
    """One channel ``C_i (j omega I - A)^-1 B_j + D_ij`` of ``sys``, shape ``(n_omega,)``.

    :func:`state_space_response` of the labelled channel at ``s = j omega``; ``omega`` in rad/s.
    """
    return state_space_response(sys, 1j * np.atleast_1d(np.asarray(omega, dtype=float)), (out, inp))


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
    if name == "L":
        lg = loop_gain_system(spec, design, load)
        return lambda omega: channel_response(lg, "u_return", "tau_m", omega)
    cl = closed_loop(spec, design, load)
    if name == "H_ny":
        def ny(omega: np.ndarray) -> np.ndarray:
            w = np.atleast_1d(np.asarray(omega, dtype=float))
            s = 1j * w
            return channel_response(cl, "y", "n", w) + s * channel_response(cl, "y", "n_dot", w)

        return ny
    out, inp = {"H_ry": ("y", "r"), "H_dy": ("y", "d"), "H_ru": ("u", "r")}[name]
    return lambda omega: channel_response(cl, out, inp, omega)


def closed_loop_poles(spec: LoopSpec, design: Design, load: Load | None = None) -> np.ndarray:
    """Eigenvalues of the interconnection's ``A`` matrix [rad/s].

    Every block is minimal, so their number equals the degree of
    :func:`seaopt.loop.responses.characteristic_polynomial`. For a free load one
    of them is at the origin (the DOB integrator cancels the load's zero).
    """
    return np.linalg.eigvals(closed_loop(spec, design, load).A)
