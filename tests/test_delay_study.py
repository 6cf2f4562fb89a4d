"""The sampled loop model against the simulator, its delay margin, the FRF offset, and the delay study.

Measured on the development machine (paper.toml, 4 kHz Tustin, I_l = 0.04 kg m^2): the model's
step response equals the simulator's to ~1e-12 N m; the eigenvalue delay margin equals the
crossover formula's to 1e-4 relative; the H1 estimate of a 25 s linear chirp equals the exact
discrete closed loop to 0.02 dB / 0.25 deg over 20-190 Hz, where the continuous H_ry is off by
1.4 dB (no delay sample) and 4.9 dB (one delay sample + 0.1 ms); the delay study's numbers are
in seaopt.timedomain.delay_study's docstring.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from seaopt.loop.controller import Design
from seaopt.loop.metrics import scenario_metrics
from seaopt.loop.model import Load
from seaopt.problem import load_problem
from seaopt.report.delay import delay_study_markdown
from seaopt.timedomain.delay_study import delay_study
from seaopt.timedomain.experiments import frf_offset, hold_delay_from_simulation, linear_spec
from seaopt.timedomain.sampled_loop import (
    discrete_loop,
    discrete_metrics,
    effective_delay,
    sampled_delay_margin,
)
from seaopt.timedomain.signals import step, time_grid
from seaopt.timedomain.simulate import SimulationSpec, simulate

PAPER = Path(__file__).parent.parent / "problems" / "paper.toml"
OPTIMUM = Design(Kp=4.6234, Kd=0.02377, wc=542.25)  # the delay-free optimum of paper.toml
LOAD = Load(I_l=0.04)
TS = 2.5e-4
#: (delay samples, computation delay [s]) of the simulated loop
DELAYS = [(0, 0.0), (1, 1e-4), (2, 0.0)]


@pytest.fixture(scope="module")
def problem():
    return load_problem(PAPER)


def _model_run(loop, r: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Torque ``y_k`` of the model's recursion (states as in DiscreteLoop.closed_loop_matrix)."""
    p, (Ac, Bc, Cc, Dc) = loop.plant, loop.controller.state_space()
    x, xc, past = np.zeros(len(p.c)), np.zeros(Ac.shape[0]), np.zeros(p.n + 1)  # past[j] = u_{k-1-j}
    y = np.zeros(r.size)
    for k in range(r.size):
        y[k] = p.c @ x
        v = np.array([r[k], y[k]])
        u = float((Cc @ xc + Dc @ v)[0])
        now = u if p.n == 0 else past[p.n - 1]
        x = p.Ad @ x + p.b_now * now + p.b_prev * past[p.n] + p.b_tot * d[k]
        xc = Ac @ xc + Bc @ v
        past = np.r_[u, past[:-1]]
    return y


@pytest.mark.parametrize(("n", "tc"), DELAYS)
def test_model_equals_the_linear_simulation(problem, n, tc):
    # an independent realisation of the plant (polynomials, not the simulator's physical states)
    spec = linear_spec(SimulationSpec(delay_samples=n, computation_delay_s=tc))
    t = time_grid(0.1, TS)
    r, d = step(t, 10.0, 0.01), step(t, 2.0, 0.05)
    sim = simulate(problem, OPTIMUM, spec, r, load=LOAD, disturbance=d, progress=False)
    model = _model_run(discrete_loop(problem, OPTIMUM, spec, LOAD), r, d)
    np.testing.assert_allclose(model, sim.y, rtol=0, atol=1e-9 * np.abs(sim.y).max())


@pytest.mark.parametrize(("n", "tc"), DELAYS)
def test_delay_margin_routes_agree(problem, n, tc):
    spec = SimulationSpec(delay_samples=n, computation_delay_s=tc)
    m = discrete_metrics(problem, OPTIMUM, spec, LOAD)
    # eigenvalue scan + bisection (1e-8 s) against the crossover formula phi / omega
    assert m.delay_margin_exact_s == pytest.approx(m.delay_margin_s, rel=1e-3)
    # the delays of the simulated loop use up the margin one for one (whole samples exactly)
    base = discrete_metrics(problem, OPTIMUM, SimulationSpec(), LOAD, exact_dm=False)
    assert m.delay_margin_s == pytest.approx(base.delay_margin_s - n * TS - tc, rel=1e-4)


def test_delay_margin_by_simulation(problem):
    """Below the eigenvalue delay margin the simulated loop settles, above it it diverges."""
    dm = sampled_delay_margin(problem, OPTIMUM, SimulationSpec(), LOAD)
    envelopes = []
    for factor in (0.95, 1.05):
        tau = factor * dm
        n = int(tau // TS)
        spec = linear_spec(SimulationSpec(delay_samples=n, computation_delay_s=tau - n * TS))
        t = time_grid(0.6, TS)
        y = simulate(problem, OPTIMUM, spec, step(t, 1.0, 0.01), load=LOAD, progress=False).y
        late, early = np.ptp(y[-400:]), np.ptp(y[800:1200])  # last 0.1 s; 0.2-0.3 s
        envelopes.append(late / early)
    assert envelopes[0] < 1e-2  # settled: the oscillation decays
    assert envelopes[1] > 3.0  # growing oscillation


@pytest.mark.parametrize(("n", "tc"), DELAYS[:2])
def test_effective_delay(problem, n, tc):
    spec = SimulationSpec(delay_samples=n, computation_delay_s=tc)
    e = effective_delay(problem, OPTIMUM, spec, LOAD)
    assert e.hold_s == pytest.approx(n * TS + tc + TS / 2, rel=1e-12)
    # the hold measured on the open-loop simulator; 2.5 us is 1 % of a sample
    assert hold_delay_from_simulation(problem, spec, LOAD) == pytest.approx(e.hold_s, abs=2.5e-6)
    # derived (hold + controller lag at the crossover) against measured (DM_c - DM_d): the rest
    # is the crossover moving with the discrete loop's larger gain; 10 % of 0.2 ms
    assert e.measured_s == pytest.approx(e.derived_s, rel=0.1)
    assert 0.0 < e.controller_s < TS / 2  # at most the derivative's half sample
    cont = scenario_metrics(problem.spec(), OPTIMUM, LOAD)
    disc = discrete_metrics(problem, OPTIMUM, spec, LOAD, exact_dm=False)
    assert e.measured_s == pytest.approx(cont.delay_margin_s - disc.delay_margin_s, rel=1e-9)


@pytest.mark.parametrize(("n", "tc", "continuous_db"), [(0, 0.0, 1.0), (1, 1e-4, 4.0)])
def test_discrete_closed_loop_explains_the_frf(problem, n, tc, continuous_db):
    fo = frf_offset(problem, OPTIMUM, SimulationSpec(delay_samples=n, computation_delay_s=tc), duration=25.0,
                    band_hz=(5.0, 200.0))
    err = fo.errors((20.0, 190.0))  # inside the sweep: its ends carry the estimate's own error
    exact = err["exact discrete closed loop"]
    assert exact["max_mag_db"] < 0.05 and exact["max_phase_deg"] < 0.5
    cont = err["continuous H_ry"]
    assert cont["max_mag_db"] > continuous_db  # the offset the continuous model cannot explain
    assert cont["max_mag_db"] > 10.0 * exact["max_mag_db"]
    # hold delay and derivative roll-off together explain nearly all of it; either alone does not
    both = err["+ roll-off and hold delay"]["max_mag_db"]
    assert both < 0.1
    alone = [v["max_mag_db"] for k, v in err.items() if k.startswith(("+ hold", "+ derivative"))]
    assert min(alone) > 3.0 * both
    assert "exact discrete closed loop" in fo.markdown()


def test_delay_aware_design_keeps_its_requirements(problem):
    """Tuned with the expected delay the sampled loop keeps the requirements; delay-free it does not."""
    # the delay-free optimum is given (tests/test_solve.py tunes it); the study tunes the others
    st = delay_study(problem, delay_free=OPTIMUM, hold_only=False, chirp_duration=20.0, step_duration=1.0)
    req = problem.requirements.active()
    free, expected, calibrated = (st.outcome(k) for k in ("delay-free", "expected delay", "calibrated"))
    # in continuous time the delay-free optimum meets its delay margin (binding) ...
    assert free.continuous_dm_s == pytest.approx(req["delay_margin_s"], rel=1e-3)
    # ... in the sampled loop it keeps less than 90 % of it, and exceeds the effort bound
    assert free.check("delay_margin_s").value < 0.9 * req["delay_margin_s"]
    assert {"delay_margin_s", "effort_max_db"} <= set(free.violated)
    # the expected delay (DM_c - DM_d of the delay-free design) recovers the margin to within 2 %
    assert expected.tuned_delay_s == pytest.approx(free.effective.measured_s, rel=1e-12)
    assert expected.check("delay_margin_s").value == pytest.approx(req["delay_margin_s"], rel=0.02)
    # calibrated: every requirement holds in the sampled loop and the simulation, within the
    # calibration's tolerances (1 us, 0.01 dB)
    assert calibrated.violated == ()
    assert calibrated.check("delay_margin_s").value >= req["delay_margin_s"] - 1e-6
    assert calibrated.check("effort_max_db").value <= req["effort_max_db"] + 0.01
    assert calibrated.check("phase_margin_deg").value >= req["phase_margin_deg"]
    assert calibrated.check("bandwidth_min").value >= req["bandwidth_min"]
    assert all(c.delay_s > 0.0 for c in st.calibration) and len(st.calibration) <= 4
    # what the delay costs: a slower loop
    assert calibrated.design.wc < free.design.wc and calibrated.bandwidth_sim < free.bandwidth_sim
    for o in st.outcomes:
        assert math.isfinite(o.step.overshoot_pct) and o.step.settling_time_s < 1.0
    md = delay_study_markdown(st)
    assert all(o.label in md for o in st.outcomes) and "**violated**" in md
    assert st.to_dict()["outcomes"][-1]["violated"] == []


def test_extra_delay_is_validated(problem):
    from seaopt.errors import ValidationError

    with pytest.raises(ValidationError, match="extra_delay_s"):
        discrete_loop(problem, OPTIMUM, SimulationSpec(), LOAD, extra_delay_s=-1e-4)
    loop = discrete_loop(problem, OPTIMUM, SimulationSpec(), LOAD)
    with pytest.raises(ValidationError, match="H_xx"):
        loop.response("H_xx", np.array([1.0]))
    later = loop.with_delay(loop.delay_s + TS)  # one more sample: L gains exactly z^-1
    w = np.array([10.0, 500.0, 5000.0])
    np.testing.assert_allclose(later.loop_gain(w), loop.loop_gain(w) * np.exp(-1j * w * TS), rtol=1e-10)
    assert dataclasses.replace(loop).stable()
