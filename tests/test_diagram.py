"""seaopt.loop.diagram: open block diagrams wired once, closed per design by an LFT.

A kept diagram must give, for every later design, the system a diagram wired for that design alone
gives (the same maps and poles), and a store must stay bounded and be reused by a Tuner.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import load_problem
from seaopt.loop import diagram, systems
from seaopt.loop.controller import BUTTERWORTH2, Design
from seaopt.loop.diagram import DIAGRAMS_KEPT, Diagrams
from seaopt.loop.maps import MAPS
from seaopt.loop.model import TABLE1, Load, lumped_actuator
from seaopt.loop.responses import LoopSpec, frequency_response
from seaopt.tuning.solve import Tuner

OMEGA = np.logspace(-1, 5, 120)  # rad/s
#: the block-diagram route agrees with the closed forms to ~1e-10 here (tests/test_systems.py)
RTOL = 1e-9
LUMPED = lumped_actuator(TABLE1)
DAMPED = lumped_actuator(dataclasses.replace(TABLE1, d_gl=5.0))  # with K_d > 0: an algebraic loop
DESIGNS = (Design(Kp=3.0, Kd=0.019, wc=105.4), Design(Kp=10.25, Kd=0.0365, wc=596.34),
           Design(Kp=0.5, Kd=0.0, wc=20.0))


@pytest.mark.parametrize("act", [LUMPED, DAMPED], ids=["table1", "d_gl=5"])
@pytest.mark.parametrize("delay", [0.0, 2e-4])
@pytest.mark.parametrize("load", [None, Load(I_l=0.04)], ids=["nominal", "I_l=0.04"])
def test_kept_diagram_closes_every_design_as_the_closed_forms(act, delay, load):
    spec = LoopSpec(act, act, BUTTERWORTH2, delay=delay)
    kept = Diagrams()
    # the Pade block stands for the delay: its error is ~1e-7 at omega T = 5 (seaopt.goals.control)
    w = OMEGA[OMEGA * delay <= 5.0]
    tol = RTOL if delay == 0.0 else 2e-7
    for d in DESIGNS:  # the diagrams are wired for the first design and reused for the others
        for name in MAPS:
            got = systems.map_response_function(spec, name, d, load, kept)(w)
            want = frequency_response(spec, name, d, w, load)
            assert_allclose(got, want, rtol=tol, atol=0.0, err_msg=f"{name} at {d}")
    assert len(kept) == 3  # closed loop, transparency loop, loop gain: wired once each


@pytest.mark.parametrize("load", [None, Load(I_l=0.04)], ids=["nominal", "I_l=0.04"])
def test_kept_and_fresh_diagrams_give_the_same_poles(load):
    spec = LoopSpec(DAMPED, DAMPED, BUTTERWORTH2)
    kept = Diagrams()
    for d in DESIGNS:
        a = np.sort_complex(systems.closed_loop_poles(spec, d, load, kept))
        b = np.sort_complex(systems.closed_loop_poles(spec, d, load))
        assert_allclose(a, b, rtol=1e-8, atol=1e-8)


def test_store_is_bounded_and_keeps_the_most_recent():
    kept = Diagrams()
    spec = LoopSpec(LUMPED, LUMPED, BUTTERWORTH2)
    loads = [Load(I_l=0.01 * (k + 1)) for k in range(DIAGRAMS_KEPT + 3)]
    for ld in loads:
        kept.open("closed_loop", spec, ld)
    assert len(kept) == DIAGRAMS_KEPT
    first = kept.open("closed_loop", spec, loads[-1])
    assert kept.open("closed_loop", spec, loads[-1]) is first  # recalled, not wired again


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="unknown diagram"):
        Diagrams().open("nyquist", LoopSpec(LUMPED, LUMPED, BUTTERWORTH2), None)


def test_tuner_wires_its_diagrams_once_across_designs():
    problem = load_problem("problems/paper.toml")
    tuner = Tuner()
    first = tuner.tune(problem)
    wired = len(tuner.diagrams())
    # a level, not the weight: the paper optimum is a vertex (K_p on its bound, w_c on the delay
    # margin), which a weight does not move
    other = dataclasses.replace(problem, requirements=problem.requirements.replace(delay_margin_s=1.5e-3))
    again = tuner.tune(other)
    assert first.status == again.status == "optimal"
    assert again.design != first.design
    assert len(tuner.diagrams()) == wired  # a second cross-check closes the kept diagrams only
    assert wired >= 3


def test_controller_system_orders_its_inputs_as_the_taps():
    spec = LoopSpec(LUMPED, LUMPED, BUTTERWORTH2)
    k = diagram.controller_system(spec, DESIGNS[0])
    assert k.input_labels == ["pd_r", "pd_y_m", "pd_ydot_m", "dob_y_m", "dob_u"]
    assert k.output_labels == ["u_c", "dhat"]
    gains = k.D[0, :3]
    assert_allclose(gains, [spec.lam + 3.0, -3.0, -0.019], rtol=1e-15)


@pytest.mark.parametrize("wc", [1e5, 1e6])
def test_a_large_dob_feedthrough_still_closes(wc):
    # Q P_n^-1 is biproper: its feedthrough grows like w_c^2 (1e8 at 1e6 rad/s), which python-control's
    # LFT calls ill-posed unless the taps are scaled (seaopt.loop.diagram._tap_scales)
    spec, d, load = LoopSpec(DAMPED, DAMPED, BUTTERWORTH2), Design(Kp=3.0, Kd=0.019, wc=wc), Load(I_l=0.04)
    for name in ("H_ry", "H_dy", "L"):
        got = systems.map_response(spec, name, d, OMEGA, load)
        assert_allclose(got, frequency_response(spec, name, d, OMEGA, load), rtol=1e-7)


def test_designs_that_scale_the_taps_alike_share_one_scaled_diagram():
    """The diagram with its taps scaled is made once per scaling; each design's loop is still its own."""
    spec, load = LoopSpec(LUMPED, LUMPED, BUTTERWORTH2), Load(I_l=0.04)
    diagram = Diagrams().open("closed_loop", spec, load)
    near = [Design(Kp=3.0, Kd=0.019, wc=wc) for wc in (100.0, 101.0)]  # the same powers of two
    far = Design(Kp=3.0, Kd=0.019, wc=1e5)
    loops = [diagram.closed(spec, d) for d in near]
    assert len(diagram.scaled) == 1
    diagram.closed(spec, far)
    assert len(diagram.scaled) == 2
    for d, sys in zip(near, loops, strict=True):
        h = systems.channel_response(sys, "y", "r", OMEGA)
        assert_allclose(h, frequency_response(spec, "H_ry", d, OMEGA, load), rtol=RTOL)


def test_one_design_closes_each_diagram_once():
    """The store keeps the last design's closed loops: a second ask is the same system, a new design
    is closed anew and equals a diagram closed for it alone."""
    spec, load, store = LoopSpec(LUMPED, LUMPED, BUTTERWORTH2), Load(I_l=0.04), Diagrams()
    first = systems.closed_loop(spec, DESIGNS[0], load, store)
    assert systems.closed_loop(spec, DESIGNS[0], load, store) is first
    assert systems.closed_loop(spec, DESIGNS[0], None, store) is not first  # another diagram
    second = systems.closed_loop(spec, DESIGNS[1], load, store)
    assert second is not first
    fresh = Diagrams().open("closed_loop", spec, load).closed(spec, DESIGNS[1])
    for sys in (second, fresh):
        h = systems.channel_response(sys, "y", "r", OMEGA)
        assert_allclose(h, frequency_response(spec, "H_ry", DESIGNS[1], OMEGA, load), rtol=RTOL)
    assert systems.closed_loop(spec, DESIGNS[0], load, store) is not first  # only the last design is kept
