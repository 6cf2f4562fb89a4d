"""Loop delay: the exact factor e^{-j omega T} in every evaluator, stability, and delay-aware tuning.

The delay in the sampled loop itself (discrete simulation, exact sampled model, delay-aware
against delay-free design there) is tested in tests/test_delay_study.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import lumped_spec

from seaopt.check import cross_check
from seaopt.errors import ValidationError
from seaopt.loop import systems
from seaopt.loop.maps import MAPS
from seaopt.loop.metrics import scenario_metrics, stability
from seaopt.loop.model import Load
from seaopt.loop.responses import LoopSpec, frequency_response
from seaopt.loop.responses_cx import casadi_map
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN
from seaopt.tuning.solve import Tuner

T = 0.5e-3  # [s], two samples at 4 kHz
OMEGA = np.logspace(-1, 4, 200)
LOADS = [None, Load(I_l=0.04), Load(I_l=10.0)]


def _rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))))


@pytest.mark.parametrize("load", LOADS, ids=["nominal", "0.04", "10"])
@pytest.mark.parametrize("name", MAPS)
def test_evaluators_agree_with_delay(name, load):
    spec = dataclasses.replace(lumped_spec(), delay=T)
    h = frequency_response(spec, name, REPORT_DESIGN, OMEGA, load)
    ld = load or Load(I_l=1.0)
    re, im = casadi_map(spec, name, nominal=load is None)(OMEGA, *REPORT_DESIGN.as_dict().values(),
                                                           ld.I_l, ld.d_l)
    assert _rel(h, np.asarray(re).ravel() + 1j * np.asarray(im).ravel()) < 1e-9
    # python-control's block diagram with an order-8 Pade block: its phase error at omega T = 5
    # (1e4 rad/s) is ~1e-7, so the routes agree to that, not to 1e-9
    assert _rel(h, systems.map_response(spec, name, REPORT_DESIGN, OMEGA, load)) < 1e-6


def test_delay_multiplies_only_the_plant():
    # L with delay is e^{-j omega T} L; the model P_n inside the DOB is not delayed
    free, delayed = lumped_spec(), dataclasses.replace(lumped_spec(), delay=T)
    load = Load(I_l=0.04)
    L0 = frequency_response(free, "L", PREVIOUS_DESIGN, OMEGA, load)
    LT = frequency_response(delayed, "L", PREVIOUS_DESIGN, OMEGA, load)
    np.testing.assert_allclose(LT, L0 * np.exp(-1j * OMEGA * T), rtol=1e-12)


@pytest.mark.parametrize("design", [PREVIOUS_DESIGN, REPORT_DESIGN], ids=["previous", "report"])
def test_delay_margin_is_used_up_by_the_delay(design):
    load = Load(I_l=0.04)
    m0 = scenario_metrics(lumped_spec(), design, load)
    mT = scenario_metrics(dataclasses.replace(lumped_spec(), delay=T), design, load)
    # same crossovers, each lag reduced by omega T: DM_T = DM_0 - T exactly
    assert mT.delay_margin_s == pytest.approx(m0.delay_margin_s - T, rel=1e-9)
    assert [c.omega for c in mT.crossovers] == pytest.approx([c.omega for c in m0.crossovers], rel=1e-9)
    # and stability is lost exactly when the delay exceeds the delay-free delay margin
    just_below = dataclasses.replace(lumped_spec(), delay=0.99 * m0.delay_margin_s)
    just_above = dataclasses.replace(lumped_spec(), delay=1.01 * m0.delay_margin_s)
    assert stability(just_below, design, load).stable
    assert not stability(just_above, design, load).stable
    result = cross_check(just_above, design, (load,), (scenario_metrics(just_above, design, load),))
    assert result.agrees, result.disagreements  # the Pade loop is unstable too


def test_negative_delay_is_rejected():
    with pytest.raises(ValidationError, match="loop_delay_s"):
        dataclasses.replace(lumped_spec(), delay=-1e-3)
    with pytest.raises(ValidationError, match="loop_delay_s"):
        LoopSpec(lumped_spec().actuator, lumped_spec().nominal, lumped_spec().filt, float("nan"))


def test_delay_aware_tuning(paper_path):
    """A design tuned with the expected delay keeps its requirements under it; the delay-free one does not."""
    free = load_problem(paper_path)
    delayed = dataclasses.replace(free, loop_delay_s=T)
    tuner = Tuner()
    r_free = tuner.tune(free, check=False)
    r_delay = tuner.tune(delayed, check=True)
    assert r_delay.status == "optimal", r_delay.message
    assert r_delay.evaluation.check.agrees
    # evaluated under the delay, the delay-free optimum loses its delay margin ...
    from seaopt.evaluate import evaluate

    d = r_free.design
    under_delay = evaluate(delayed, Kp=d.Kp, Kd=d.Kd, wc=d.wc, check=False)
    assert "delay_margin_s" in under_delay.violated
    assert under_delay.scenarios[0].delay_margin_s == pytest.approx(1.25e-3 - T, rel=1e-4)
    # ... while the delay-aware one keeps DM >= 1.25 ms on top of the delay, at a lower w_c
    assert r_delay.evaluation.feasible
    assert r_delay.design.wc < r_free.design.wc
    assert r_delay.objective > r_free.objective


@pytest.mark.parametrize("samples", [0, 1, 2])
def test_loop_delay_is_the_sampled_loop_at_low_frequency(paper_path, samples):
    """The continuous loop with T = (n + 1/2) Ts is the simulated (sampled) loop's low-frequency limit.

    The sampled loop (seaopt.timedomain.sampled_loop: Tustin controller, ZOH plant, n delay samples) differs
    from L e^{-j omega T} only by the discretisation: measured 5e-7 at 1 rad/s growing like omega^2
    (1.3e-3 at 50 rad/s) in magnitude, 3e-4 rad in phase at 50 rad/s, where leaving out the hold's
    half sample would cost 6.5e-3 rad.
    """
    from seaopt.loop.controller import Design
    from seaopt.timedomain.sampled_loop import discrete_loop
    from seaopt.timedomain.simulate import SimulationSpec

    problem = load_problem(paper_path)
    design, load, Ts = Design(Kp=4.6234, Kd=0.02377, wc=542.25), Load(I_l=0.04), 2.5e-4
    omega = np.array([1.0, 10.0, 50.0])
    sampled = discrete_loop(problem, design, SimulationSpec(delay_samples=samples), load).loop_gain(omega)
    spec = dataclasses.replace(problem.spec(), delay=(samples + 0.5) * Ts)
    ratio = sampled / frequency_response(spec, "L", design, omega, load)
    np.testing.assert_allclose(np.abs(ratio), 1.0, atol=2e-3)
    np.testing.assert_allclose(np.angle(ratio), 0.0, atol=1e-3)  # [rad]
