"""The report's block diagram in python-control: its blocks, wired once per plant and load.

The independent route of :mod:`seaopt.loop.systems` builds every closed loop from these blocks
(minimal realisations, :func:`seaopt.loop.statespace.realise`). The wiring is split in two:

- the *open diagram*: the plant-side blocks (actuator, load, the loop delay) and the summing
  junctions, wired by signal name by :func:`control.interconnect`, with the controller cut out.
  Its extra inputs are the controller's outputs ``u_c, dhat``; its extra outputs are the
  controller's inputs ``r, y_m, ydot_m`` (PD) and ``y_m, u`` (DOB). It depends on the plant, the
  load and the delay only, so :class:`Diagrams` builds it once and keeps it;
- the *controller*: the PD gains and the DOB block of one design, side by side
  (:func:`control.append`), closed around the open diagram by python-control's linear fractional
  transformation (:meth:`control.StateSpace.lft`).

The LFT also resolves the algebraic loop that a sensor damper (``d_gl > 0``) and ``K_d > 0``
make (``tau_m -> tau_dot -> u_c -> u -> tau_m`` has no dynamics; :func:`control.interconnect`
refuses it), exactly. Every result is balanced by an exact power-of-two state scaling
(:func:`seaopt.loop.statespace.balance`).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .controller import Design
from .model import Actuator, Load
from .poly import polymul
from .responses import LoopSpec
from .statespace import balance, realise

__all__ = ["actuator_block", "load_block", "dob_block", "pd_block", "delay_block", "controller_system",
           "OpenDiagram", "Diagrams", "PADE_ORDER", "CLOSED_LOOP_INPUTS", "CLOSED_LOOP_OUTPUTS",
           "TRANSPARENCY_INPUTS", "DIAGRAMS_KEPT"]

#: Exogenous inputs and outputs of the closed loop.
CLOSED_LOOP_INPUTS = ("r", "d", "n", "n_dot")
CLOSED_LOOP_OUTPUTS = ("y", "u")
#: Exogenous inputs of the transparency loop: imposed load velocity and acceleration.
TRANSPARENCY_INPUTS = ("q_l_dot", "q_l_ddot")
#: order of the Pade approximation of the loop delay: its phase error at omega T = 1 is ~1e-18
PADE_ORDER = 8
#: open diagrams a :class:`Diagrams` keeps (least recently used dropped first)
DIAGRAMS_KEPT = 64
#: tap scalings an :class:`OpenDiagram` keeps (all dropped when a new one would exceed it)
SCALINGS_KEPT = 8

#: where the controller's outputs enter the open diagram, and where its inputs are tapped
_FEEDS = ("u_sum.u_c", "u_sum.dhat")
_TAPS = ("r_pass.r_k", "y_sum.y_m", "ydot_sum.ydot_m", "y_sum.y_m", "u_sum.u")
_TAP_NAMES = ("pd_r", "pd_y_m", "pd_ydot_m", "dob_y_m", "dob_u")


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


def pd_block(spec: LoopSpec, design: Design) -> ct.StateSpace:
    """Feedforward + PD as static gains: ``u_c = (lambda + K_p) r - K_p y_m - K_d ydot_m``.

    Inputs ``r, y_m`` [N m] and ``ydot_m`` [N m/s], output ``u_c`` [N m].
    """
    gains = [[spec.lam + design.Kp, -design.Kp, -design.Kd]]
    return ct.ss(
        np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)), gains,
        inputs=["r", "y_m", "ydot_m"], outputs=["u_c"], name="pd",
    )


def controller_system(spec: LoopSpec, design: Design) -> ct.StateSpace:
    """The PD and the DOB of ``design`` side by side: ``(r, y_m, ydot_m, y_m, u) -> (u_c, dhat)``.

    The lower system of :meth:`OpenDiagram.closed` (the order of the open diagram's taps and feeds).
    """
    both = ct.append(pd_block(spec, design), dob_block(spec, design.wc))
    return ct.ss(both.A, both.B, both.C, both.D, inputs=list(_TAP_NAMES), outputs=["u_c", "dhat"])


def delay_block(spec: LoopSpec, inp: str, out: str) -> list[ct.StateSpace]:
    """The loop delay ``e^{-sT}`` from ``inp`` to ``out`` as a Pade block (a junction without delay).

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


def _junctions() -> list[ct.StateSpace]:
    """The controller's summing junctions, and ``r`` passed through to the PD's tap."""
    return [
        ct.summing_junction(["u_c", "-dhat"], "u", name="u_sum"),
        ct.summing_junction(["tau", "n"], "y_m", name="y_sum"),
        ct.summing_junction(["tau_dot", "n_dot"], "ydot_m", name="ydot_sum"),
        ct.summing_junction(["r"], "r_k", name="r_pass"),
    ]


def _plant_blocks(spec: LoopSpec, load: Load | None) -> list[ct.StateSpace]:
    """Loaded actuator + load, or the nominal actuator with the load locked."""
    if load is None:
        return [actuator_block(spec.nominal, load_input=False)]
    return [actuator_block(spec.actuator), load_block(load)]


@dataclass(frozen=True)
class OpenDiagram:
    """The block diagram with the controller cut out (see the module docstring).

    Attributes
    ----------
    system : control.StateSpace
        Inputs: ``inputs`` then ``u_c, dhat``; outputs: ``outputs`` then the five controller taps.
    inputs, outputs : tuple of str
        The exogenous signals of the closed loop.
    sign : float
        Factor on the closed loop's outputs (-1 for the loop gain's ``-u``).
    """

    system: ct.StateSpace
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    sign: float = 1.0
    #: ``system`` with its taps scaled (:func:`_tap_scales`), by the scales: the designs of one
    #: problem share a few, and each new one would otherwise copy the diagram into a new system
    scaled: dict[tuple[float, ...], ct.StateSpace] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def wire(cls, blocks: list[ct.StateSpace], inputs: Sequence[str], inplist: Sequence[str],
             outputs: Sequence[str], outlist: Sequence[str], ignore: Sequence[str] = (),
             sign: float = 1.0) -> OpenDiagram:
        """Interconnect ``blocks`` and the junctions, exposing the controller's taps and feeds."""
        system = ct.interconnect(
            [*blocks, *_junctions()],
            inplist=[*inplist, *_FEEDS], inputs=[*inputs, "u_c", "dhat"],
            outlist=[*outlist, *_TAPS], outputs=[*outputs, *_TAP_NAMES],
            ignore_inputs=list(ignore),
        )
        return cls(system, tuple(inputs), tuple(outputs), sign)

    def closed(self, spec: LoopSpec, design: Design,
               controller: ct.StateSpace | None = None) -> ct.StateSpace:
        """The loop closed by the controller of ``design``: exogenous inputs to outputs, balanced.

        ``controller``: :func:`controller_system` of ``spec`` and ``design``, if already built.
        """
        k = controller_system(spec, design) if controller is None else controller
        t = _tap_scales(self.system, k)
        if t not in self.scaled:
            if len(self.scaled) >= SCALINGS_KEPT:
                self.scaled.clear()
            self.scaled[t] = _scaled_plant(self.system, t)
        closed = self.scaled[t].lft(_scaled_controller(k, t), len(_FEEDS), len(_TAPS))
        A, B, C, D = balance(closed.A, closed.B, closed.C, closed.D)
        return ct.ss(A, B, self.sign * C, self.sign * D, inputs=list(self.inputs), outputs=list(self.outputs))


def _tap_scales(g: ct.StateSpace, k: ct.StateSpace) -> tuple[float, ...]:
    """Powers of two ``t_j`` that balance the LFT: tap ``j`` times ``t_j`` in ``g``, over ``t_j`` in ``k``.

    The DOB's feedthrough from ``y_m`` grows like ``w_c^2`` (``Q P_n^-1`` is biproper): at
    ``w_c = 1e6`` rad/s it is ~1e8, and python-control's well-posedness test (the rank of
    ``[[I, -D22], [-Dk, I]]``, relative to its largest singular value) then calls a well-posed
    loop singular. The scaling leaves every loop product ``D22[j, :] Dk[:, j]`` and the closed
    loop unchanged; ``t_j`` balances the two sides (exact in binary floating point).
    """
    n_taps = len(_TAPS)
    d22 = np.asarray(g.D, dtype=float)[-n_taps:, -len(_FEEDS):]
    dk = np.asarray(k.D, dtype=float)
    t = [1.0] * n_taps
    for j in range(n_taps):
        a, b = float(np.max(np.abs(dk[:, j]))), float(np.max(np.abs(d22[j, :])))
        if a > 0.0:
            t[j] = 2.0 ** round(0.5 * math.log2(a / b) if b > 0.0 else max(math.log2(a), 0.0))
    return tuple(t)


def _scaled_plant(g: ct.StateSpace, t: tuple[float, ...]) -> ct.StateSpace:
    """``g`` with its tap outputs (the last ``len(t)``) multiplied by ``t``."""
    C, D = np.array(g.C, dtype=float), np.array(g.D, dtype=float)
    C[-len(t):] *= np.array(t)[:, None]
    D[-len(t):] *= np.array(t)[:, None]
    return ct.ss(g.A, g.B, C, D, inputs=g.input_labels, outputs=g.output_labels)


def _scaled_controller(k: ct.StateSpace, t: tuple[float, ...]) -> ct.StateSpace:
    """``k`` with its inputs (the taps) divided by ``t``."""
    scale = np.array(t)[None, :]
    return ct.ss(k.A, np.asarray(k.B) / scale, k.C, np.asarray(k.D) / scale,
                 inputs=k.input_labels, outputs=k.output_labels)


def open_closed_loop(spec: LoopSpec, load: Load | None) -> OpenDiagram:
    """The torque loop: inputs ``r, d, n, n_dot``, outputs ``y`` (the torque) and ``u`` (the command)."""
    blocks = [*_plant_blocks(spec, load), ct.summing_junction(["u", "d"], "tau_cmd", name="tau_m_sum"),
              *delay_block(spec, "tau_cmd", "tau_m")]
    feeds = ["r_pass.r", "tau_m_sum.d", "y_sum.n", "ydot_sum.n_dot"]
    taps = ["actuator.tau", "u_sum.u"]
    return OpenDiagram.wire(blocks, CLOSED_LOOP_INPUTS, feeds, CLOSED_LOOP_OUTPUTS, taps)


def open_transparency_loop(spec: LoopSpec, nominal: bool) -> OpenDiagram:
    """The loop with the load motion imposed (no load block): inputs ``q_l_dot, q_l_ddot``, output ``y``."""
    act = spec.nominal if nominal else spec.actuator
    blocks = [actuator_block(act), ct.summing_junction(["u"], "tau_cmd", name="tau_m_sum"),
              *delay_block(spec, "tau_cmd", "tau_m")]
    return OpenDiagram.wire(blocks, TRANSPARENCY_INPUTS, ["actuator.v_l", "actuator.v_l_dot"], ["y"],
                            ["actuator.tau"], ignore=["r_pass.r", "y_sum.n", "ydot_sum.n_dot"])


def open_loop_gain(spec: LoopSpec, load: Load | None) -> OpenDiagram:
    """The diagram broken at the plant input: input ``tau_m``, output ``u_return = -u`` (delayed)."""
    blocks = [*_plant_blocks(spec, load), *delay_block(spec, "u", "u_delayed")]
    return OpenDiagram.wire(blocks, ["tau_m"], ["actuator.tau_m"], ["u_return"], ["delay.u_delayed"],
                            ignore=["r_pass.r", "y_sum.n", "ydot_sum.n_dot"], sign=-1.0)


class Diagrams:
    """Open diagrams built once per loop, load and kind, and closed per design.

    A :class:`~seaopt.tuning.solve.Tuner` keeps one across its designs, so the cross-check of each
    new design only closes the kept diagrams (one LFT each) instead of wiring them again. At most
    :data:`DIAGRAMS_KEPT` are kept.
    """

    def __init__(self) -> None:
        self._open: OrderedDict[Hashable, OpenDiagram] = OrderedDict()
        # the last design's controller and closed loops: one design's checks close each diagram once
        self._design: tuple[LoopSpec, Design] | None = None
        self._controller: ct.StateSpace | None = None
        self._closed: dict[Hashable, ct.StateSpace] = {}

    def __len__(self) -> int:
        return len(self._open)

    def open(self, kind: str, spec: LoopSpec, load: Load | None, nominal: bool = False) -> OpenDiagram:
        """The open diagram of ``kind`` ("closed_loop", "transparency" or "loop_gain"), wired on first use."""
        key = (kind, spec, load, nominal)
        if key in self._open:
            self._open.move_to_end(key)
            return self._open[key]
        if kind == "closed_loop":
            made = open_closed_loop(spec, load)
        elif kind == "transparency":
            made = open_transparency_loop(spec, nominal)
        elif kind == "loop_gain":
            made = open_loop_gain(spec, load)
        else:
            raise ValueError(f"unknown diagram {kind!r}")
        self._open[key] = made
        if len(self._open) > DIAGRAMS_KEPT:
            self._open.popitem(last=False)
        return made

    def closed(self, kind: str, spec: LoopSpec, load: Load | None, design: Design,
               nominal: bool = False) -> ct.StateSpace:
        """:meth:`open` of ``kind`` closed by ``design`` (:meth:`OpenDiagram.closed`).

        The controller and the closed loops of the last design asked for are kept, so the
        checks of one design build its controller once and close each diagram once.
        """
        if self._controller is None or self._design != (spec, design):
            self._design, self._controller, self._closed = (spec, design), controller_system(spec, design), {}
        key = (kind, load, nominal)
        if key not in self._closed:
            self._closed[key] = self.open(kind, spec, load, nominal).closed(spec, design, self._controller)
        return self._closed[key]
