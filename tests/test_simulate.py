"""Time-domain simulation: linear limit against the continuous loop, noise, friction, limiter, speed."""

from __future__ import annotations

import dataclasses
import importlib
import math
import time
from pathlib import Path

import control as ct
import numpy as np
import pytest

from seaopt.errors import SeaoptError, ValidationError
from seaopt.loop.controller import BUTTERWORTH2, Design
from seaopt.loop.model import TABLE1, Load, loaded_plant, lumped_actuator, three_body_actuator
from seaopt.loop.responses import LoopSpec, frequency_response
from seaopt.loop.systems import closed_loop
from seaopt.references import PREVIOUS_DESIGN
from seaopt.timedomain import sim_stepping as stepping
from seaopt.timedomain.discretize import discretize
from seaopt.timedomain.signals import chirp, step, step_metrics, time_grid
from seaopt.timedomain.sim_budget import SimulationBudget
from seaopt.timedomain.sim_plant import lumped_state_space
from seaopt.timedomain.simulate import SimulationSpec, simulate

# the module itself (a package-level re-export of the function `simulate` would shadow the attribute)
sim = importlib.import_module("seaopt.timedomain.simulate")

#: the report's optimum as printed in its simulation section (Kp, Kd, wc), and the previous design
PAPER = Design(Kp=4.6234, Kd=0.02377, wc=542.25)
DESIGNS = {"paper": PAPER, "previous": PREVIOUS_DESIGN}
LOAD = Load(I_l=0.04)  # the report's worst-case load
I_G = 0.0789  # gear inertia of the three-body variant (as in conftest.SPECS)
QUIET = {"friction": "none", "input_noise_var": 0.0, "measurement_noise_var": 0.0}


def _continuous_y(design: Design, plant_model: str, t: np.ndarray, r: np.ndarray) -> np.ndarray:
    """r -> y of the continuous loop (ideal derivative, no delay) on an 8x finer grid, at ``t``."""
    act = three_body_actuator(TABLE1, I_g=I_G) if plant_model == "three_body" else lumped_actuator(TABLE1)
    sys = closed_loop(LoopSpec(act, lumped_actuator(TABLE1), BUTTERWORTH2), design, LOAD)[0, 0]
    fine = np.arange(t.size * 8) * (t[1] - t[0]) / 8
    return ct.forced_response(sys, fine, np.interp(fine, t, r)).outputs[::8]


def _max_error(design: Design, plant_model: str, Ts: float, signal: str) -> float:
    spec = SimulationSpec(Ts=Ts, plant_model=plant_model, I_g=I_G if plant_model == "three_body" else 0.0,
                          **QUIET)
    t = time_grid(0.3, Ts)
    r = step(t) if signal == "step" else chirp(t, f0=1.0, f1=100.0, T=0.3)
    res = simulate(TABLE1, design, spec, r, load=LOAD)
    return float(np.max(np.abs(res.y - _continuous_y(design, plant_model, t, r))))


def test_lumped_plant_is_the_loaded_plant():
    # tau_m -> tau of the 4-state lumped model against docs/formulation.md's P(s), also with d_gl, d_l > 0
    for params, load in ((TABLE1, LOAD), (dataclasses.replace(TABLE1, d_gl=5.0), Load(I_l=2.0, d_l=0.3))):
        pl = lumped_state_space(params, load)
        sys = ct.ss(pl.A, pl.b_m[:, None], pl.c[None, :], 0.0)
        num, den = loaded_plant(lumped_actuator(params), load.I_l, load.d_l)
        s = 1j * np.geomspace(0.1, 1e4, 30)
        np.testing.assert_allclose(sys(s).ravel(), np.polyval(num, s) / np.polyval(den, s), rtol=1e-10)


@pytest.mark.parametrize("plant_model", ["lumped", "three_body"])
@pytest.mark.parametrize("name", list(DESIGNS))
def test_linear_limit_converges_to_continuous_loop(name, plant_model):
    # with friction, noise, limiter and delay off, the sampled loop tends to the continuous one
    # as O(Ts): zero-order hold and Tustin with the 2 / Ts derivative roll-off are first order
    design = DESIGNS[name]
    for signal in ("step", "chirp"):
        coarse, fine = (_max_error(design, plant_model, Ts, signal) for Ts in (2.5e-4, 1.25e-4))
        assert coarse < (0.05 if signal == "step" else 0.7)  # of a 1 N m step / 1 N m chirp
        assert 0.4 < fine / coarse < 0.6, (signal, coarse, fine)


@pytest.mark.parametrize("n", [0, 1, 3])
def test_matches_the_discrete_closed_loop_with_delay(n):
    # independent route: zoh of P(s) (python-control), the discrete controller, z^-n, interconnected
    Ts = 2.5e-4
    spec = SimulationSpec(Ts=Ts, delay_samples=n, **QUIET)
    t = time_grid(0.1, Ts)
    r = chirp(t, f0=5.0, f1=200.0, T=0.1)
    res = simulate(TABLE1, PAPER, spec, r, load=LOAD)
    act = lumped_actuator(TABLE1)
    Ac, Bc, Cc, Dc = discretize(LoopSpec(act, act, BUTTERWORTH2), PAPER, Ts, "tustin").state_space()
    ctrl = ct.ss(Ac, Bc, Cc, Dc, Ts, inputs=["r", "y"], outputs=["u"])
    delay = ct.ss(ct.tf([1.0], [1.0] + [0.0] * n, Ts), inputs=["u"], outputs=["tau_m"])
    plant = ct.c2d(ct.ss(ct.tf(*loaded_plant(act, LOAD.I_l, 0.0))), Ts, "zoh")
    plant = ct.ss(plant, inputs=["tau_m"], outputs=["y"])
    loop = ct.interconnect([ctrl, delay, plant], inplist=["r"], outlist=["y", "tau_m"])
    out = ct.forced_response(loop, t, r).outputs
    np.testing.assert_allclose(res.y, out[0], atol=1e-9 * np.abs(out[0]).max())
    np.testing.assert_allclose(res.tau_m, out[1], atol=1e-9 * np.abs(out[1]).max())


def test_computation_delay_tends_to_one_more_sample():
    Ts = 2.5e-4
    t = time_grid(0.05, Ts)
    runs = [simulate(TABLE1, PAPER, SimulationSpec(Ts=Ts, **QUIET, **kw), step(t), load=LOAD).y
            for kw in ({"computation_delay_s": Ts * (1 - 1e-9)}, {"delay_samples": 1}, {})]
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-6
    assert np.max(np.abs(runs[0] - runs[2])) > 1e-3


def test_seeded_noise_is_reproducible_and_has_the_given_variance():
    spec = SimulationSpec(friction="none")
    t = time_grid(0.5, spec.Ts)
    r = chirp(t, f0=1.0, f1=50.0, T=0.5)
    a, b, c = (simulate(TABLE1, PAPER, spec, r, load=LOAD, seed=s) for s in (7, 7, 8))
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.u, b.u)
    assert np.max(np.abs(a.y - c.y)) > 1e-4
    # measured minus true torque is the measurement noise, per-sample variance 1e-10
    assert np.var(a.y_m - a.y) == pytest.approx(1e-10, rel=0.1)  # 2000 samples: 3 % standard error


def test_vm_and_compiled_updates_agree():
    spec = SimulationSpec(torque_limit=20.0, delay_samples=1, substeps=2, load_coulomb=0.5)
    t = time_grid(0.1, spec.Ts)
    runs = [simulate(TABLE1, PAPER, dataclasses.replace(spec, jit=j), chirp(t, T=0.1),
                     load=LOAD, seed=3) for j in (False, True)]
    assert [r.backend for r in runs] == ["casadi-vm", "casadi-jit"]
    np.testing.assert_allclose(runs[0].y, runs[1].y, rtol=0, atol=1e-10)


def test_failed_compilation_falls_back_to_the_vm(monkeypatch):
    monkeypatch.setitem(stepping._JIT_OPTIONS, "flags", ["--not-a-compiler-flag"])
    stepping.chunk_function.cache_clear()
    try:
        spec = SimulationSpec(**QUIET)
        t = time_grid(0.01, spec.Ts)
        assert simulate(TABLE1, PAPER, spec, step(t), load=LOAD).backend == "casadi-vm"
        with pytest.raises(SeaoptError, match=r"simulation\.jit"):
            simulate(TABLE1, PAPER, dataclasses.replace(spec, jit=True), step(t), load=LOAD)
    finally:
        stepping.chunk_function.cache_clear()  # no fall-back left cached for later tests


def test_saturation_limits_the_applied_torque():
    spec = SimulationSpec(torque_limit=5.0, delay_samples=1)
    t = time_grid(0.2, spec.Ts)
    res = simulate(TABLE1, PAPER, spec, step(t, 4.0), load=LOAD)
    assert np.max(np.abs(res.tau_m)) <= 5.0
    assert np.max(np.abs(res.u)) > 5.0  # the limiter is active
    np.testing.assert_array_equal(res.tau_m[1:], np.clip(res.u[:-1], -5.0, 5.0))


@pytest.mark.parametrize("friction", ["coulomb", "tanh"])
def test_friction_stops_a_free_running_motor(friction):
    # open loop (no controller), zero command, the chain coasting at 5 rad/s
    common = {"input_noise_var": 0.0, "measurement_noise_var": 0.0, "initial_velocity": 5.0}
    t = time_grid(1.0, 2.5e-4)
    coast = simulate(TABLE1, None, SimulationSpec(friction="none", **common), 0 * t, load=LOAD)
    res = simulate(TABLE1, None, SimulationSpec(friction=friction, **common), 0 * t, load=LOAD)
    late = t > 0.5
    assert np.all(np.abs(coast.dq_m[late]) > 1e-3)  # viscous friction alone: exponential decay
    assert np.max(np.abs(res.dq_m[late])) < 1e-6  # Coulomb friction: stopped in finite time
    assert np.max(np.abs(res.dq_l[late])) < 1e-5
    assert np.max(np.abs(res.friction)) <= TABLE1.d_cm * (1 + 1e-12)
    # Coulomb deceleration ~ (d_cm + d_m v) / (I_m + I_l): slower motor at every sample before the stop
    assert np.all(np.abs(res.dq_m[t < 0.2]) < np.abs(coast.dq_m[t < 0.2]) + 1e-12)


def test_open_loop_command_is_the_reference():
    spec = SimulationSpec(**QUIET)
    t = time_grid(0.01, spec.Ts)
    res = simulate(TABLE1, None, spec, step(t, 2.0), load=LOAD)
    np.testing.assert_array_equal(res.u, res.r)


def test_step_metrics_of_the_paper_design():
    spec = SimulationSpec(**QUIET)
    t = time_grid(0.5, spec.Ts)
    m = step_metrics(simulate(TABLE1, PAPER, spec, step(t, 1.0, t_step=0.01), load=LOAD))
    # a free load: the loaded DC gain H_ry(0) is below 1 (docs/formulation.md section 1), evaluated
    # independently
    h0 = abs(frequency_response(LoopSpec(lumped_actuator(TABLE1), lumped_actuator(TABLE1), BUTTERWORTH2),
                                "H_ry", PAPER, np.array([1e-3]), LOAD)[0])
    assert m.steady_state_error == pytest.approx(1.0 - h0, rel=1e-3)
    assert 0.0 <= m.overshoot_pct < 5.0
    assert 0.005 < m.settling_time_s < 0.1


def test_step_metrics_rejects_a_non_step():
    spec = SimulationSpec(**QUIET)
    t = time_grid(0.01, spec.Ts)
    with pytest.raises(ValidationError, match="step"):
        step_metrics(simulate(TABLE1, PAPER, spec, chirp(t), load=LOAD))


def test_chirp_is_the_reports_linear_sweep():
    t = time_grid(200.0, 2.5e-4)
    r = chirp(t)
    assert r.size == 800_000 and np.max(np.abs(r)) == pytest.approx(10.0, rel=1e-4)
    # report Fig. 14: 10 ... 10.5 s are "frequencies of around 10 Hz"; 4 f zero crossings in 2 s
    window = (t >= 10.0) & (t < 12.0)
    crossings = np.count_nonzero(np.diff(np.signbit(r[window])))
    assert crossings / 4 == pytest.approx(0.1 + 199.9 * 11.0 / 200.0, abs=0.3)


def test_800k_sample_chirp_is_fast(capsys):
    # the report's run: 200 s chirp at 4 kHz with noise and Coulomb friction (compilation excluded)
    spec = SimulationSpec()
    t = time_grid(200.0, spec.Ts)
    start = time.perf_counter()
    res = simulate(TABLE1, PAPER, spec, chirp(t), load=LOAD, progress=False)
    total = time.perf_counter() - start
    assert res.y.size == 800_000 and np.all(np.isfinite(res.y))
    assert total < 20.0, f"{total:.2f} s ({res.backend}, stepping {res.elapsed_s:.2f} s)"
    with capsys.disabled():
        print(f"\n800k-sample chirp: {total:.2f} s total, {res.elapsed_s:.2f} s stepping ({res.backend})")


def test_progress_callback_sees_every_chunk():
    seen = []
    spec = SimulationSpec(**QUIET)
    simulate(TABLE1, PAPER, spec, np.zeros(12_000), load=LOAD, progress=lambda k, n: seen.append((k, n)))
    assert seen[-1][0] >= 12_000 and len(seen) >= 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"delay_samples": -1}, "simulation.delay_samples"),
        ({"delay_samples": 1.5}, "simulation.delay_samples"),
        ({"input_noise_var": math.inf}, "simulation.input_noise_var"),
        ({"measurement_noise_var": math.nan}, "simulation.measurement_noise_var"),
        ({"input_noise_var": -0.1}, "simulation.input_noise_var"),
        ({"Ts": 0.0}, "simulation.Ts"),
        ({"computation_delay_s": 2.5e-4}, "simulation.computation_delay_s"),
        ({"torque_limit": 0.0}, "simulation.torque_limit"),
        ({"plant_model": "three_body"}, "simulation.I_g"),
        ({"friction": "stribeck"}, "simulation.friction"),
        ({"method": "euler"}, "simulation.method"),
        ({"substeps": 0}, "simulation.substeps"),
    ],
)
def test_spec_validation(kwargs, match):
    with pytest.raises(ValidationError, match=match.replace(".", r"\.")):
        SimulationSpec(**kwargs)


def test_sample_time_above_the_dob_nyquist_limit_is_rejected():
    spec = SimulationSpec(Ts=0.01, **QUIET)  # pi / Ts = 314 rad/s < w_c = 542 rad/s
    with pytest.raises(ValidationError, match=r"simulation\.Ts"):
        simulate(TABLE1, PAPER, spec, np.zeros(10), load=LOAD)


def test_signal_and_friction_checks_in_simulate():
    spec = SimulationSpec(**QUIET)
    with pytest.raises(ValidationError, match="reference"):
        simulate(TABLE1, PAPER, spec, np.array([0.0, np.nan]), load=LOAD)
    with pytest.raises(ValidationError, match="disturbance"):
        simulate(TABLE1, PAPER, spec, np.zeros(10), load=LOAD, disturbance=np.zeros(9))
    with pytest.raises(ValidationError, match=r"simulation\.v_eps"):
        simulate(TABLE1, PAPER, SimulationSpec(friction="tanh", v_eps=1e-4), np.zeros(10), load=LOAD)
    with pytest.raises(ValidationError, match=r"simulation\.I_g"):
        simulate(TABLE1, PAPER, SimulationSpec(plant_model="three_body", I_g=1.0), np.zeros(10), load=LOAD)


@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_general_controller_state_space_reproduces_the_design_route(method):
    """The same discrete matrices passed as a ControllerStateSpace give the identical run (to rounding)."""
    spec = SimulationSpec(method=method, friction="coulomb", delay_samples=1, torque_limit=20.0)
    act = lumped_actuator(TABLE1)
    Ac, Bc, Cc, Dc = discretize(LoopSpec(act, act, BUTTERWORTH2), PAPER, spec.Ts, method).state_space()
    general = sim.ControllerStateSpace(Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc, Ts=spec.Ts)
    t = time_grid(0.05, spec.Ts)
    ref = step(t, 1.0, 0.005)
    a = simulate(TABLE1, PAPER, spec, ref, load=LOAD, seed=3, progress=False)
    b = simulate(TABLE1, general, spec, ref, load=LOAD, seed=3, progress=False)
    np.testing.assert_allclose(b.y, a.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.u, a.u, rtol=0, atol=1e-12)
    assert general.order == Ac.shape[0]


def test_static_general_controller_is_a_gain():
    """u = 4 r - 3 y_m with no states: the command sample by sample (no delay, no limiter)."""
    gain = sim.ControllerStateSpace(Ac=np.zeros((0, 0)), Bc=np.zeros((0, 2)), Cc=np.zeros((1, 0)),
                                    Dc=np.array([[4.0, -3.0]]), Ts=2.5e-4)
    spec = SimulationSpec(**QUIET)
    t = time_grid(0.01, spec.Ts)
    res = simulate(TABLE1, gain, spec, step(t), load=LOAD, progress=False)
    np.testing.assert_allclose(res.u, 4.0 * res.r - 3.0 * res.y_m, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"Bc": np.zeros((2, 1))}, "controller.Bc"),
    ({"Dc": np.zeros((2, 2))}, "controller.Dc"),
    ({"Ac": np.full((2, 2), np.nan)}, "controller.Ac"),
    ({"Ts": -1.0}, "controller.Ts"),
])
def test_general_controller_validation(kwargs, match):
    base = {"Ac": np.zeros((2, 2)), "Bc": np.zeros((2, 2)), "Cc": np.zeros((1, 2)), "Dc": np.zeros((1, 2)),
            "Ts": 2.5e-4}
    with pytest.raises(ValidationError, match=match):
        sim.ControllerStateSpace(**{**base, **kwargs})


def test_general_controller_at_another_sample_time_is_rejected():
    ctrl = sim.ControllerStateSpace(Ac=np.zeros((0, 0)), Bc=np.zeros((0, 2)), Cc=np.zeros((1, 0)),
                                    Dc=np.array([[1.0, 0.0]]), Ts=1e-3)
    with pytest.raises(ValidationError, match="controller.Ts"):
        simulate(TABLE1, ctrl, SimulationSpec(), np.ones(10), load=LOAD, progress=False)


# ----------------------------------------------------------------------- divergence and budget

#: positive feedback u = r + 20 y_m: a DC loop gain of 20 I_l / (I_m + I_l) = 2.4, a real unstable pole
RUNAWAY = sim.ControllerStateSpace(Ac=np.zeros((0, 0)), Bc=np.zeros((0, 2)), Cc=np.zeros((1, 0)),
                                   Dc=np.array([[1.0, 20.0]]), Ts=2.5e-4)


def test_a_diverging_loop_is_flagged_and_stopped():
    spec = SimulationSpec(**QUIET)
    t = time_grid(10.0, spec.Ts)  # 40,000 samples: eight chunks, of which only the first is run
    res = simulate(TABLE1, RUNAWAY, spec, step(t, 1.0, 0.001), load=LOAD, progress=False)
    assert res.diverged and res.diverged_at_s < 0.1
    assert "the closed loop diverged at t = " in res.message and "exceeds" in res.message
    k = int(round(res.diverged_at_s / spec.Ts))
    bound = sim.DIVERGENCE_FACTOR * 1.0  # the reference's 1 N m: no noise, no friction
    assert abs(res.y[k]) > bound >= np.max(np.abs(res.y[:k]))  # the first sample beyond the bound
    assert np.all(np.isnan(res.y[stepping.CHUNK :]))  # the chunks after it are not simulated
    m = step_metrics(res)
    assert all(math.isnan(v) for v in (m.overshoot_pct, m.settling_time_s, m.steady_state_error))


def test_a_value_that_is_no_longer_finite_is_divergence():
    t = np.arange(5) * 2.5e-4
    cols = {"y": np.array([0.0, 1.0, 2.0, 3.0, 4.0]), "u": np.array([0.0, 1.0, np.inf, np.nan, np.nan])}
    at, message = sim._divergence(t, cols, 1e3, "closed loop")
    assert at == t[2] and message == "the closed loop diverged at t = 0.0005 s: a signal is no longer finite"
    at, message = sim._divergence(t, {"y": cols["y"]}, 1e3, "closed loop")
    assert math.isnan(at) and message == ""


@pytest.mark.parametrize("n", [4, 5])
def test_divergence_agrees_with_the_exact_sampled_loop(n):
    """The report's optimum is stable in the sampled loop with 4 delay samples, unstable with 5."""
    from seaopt.problem import load_problem
    from seaopt.timedomain.sampled_loop import discrete_loop

    problem = load_problem(Path(__file__).parent.parent / "problems" / "paper.toml")  # Table 1, I_l = 0.04
    spec = SimulationSpec(delay_samples=n)
    res = simulate(problem, PAPER, spec, chirp(time_grid(5.0, spec.Ts), T=5.0), load=LOAD, progress=False)
    stable = discrete_loop(problem, PAPER, spec, LOAD).stable()
    assert res.diverged is (not stable) and stable is (n == 4)
    assert (res.message != "") is res.diverged
    if stable:  # far below the bound (1000 x the 10 N m chirp and more), though close to instability
        assert np.max(np.abs(res.y)) < 0.1 * sim.DIVERGENCE_FACTOR * 10.0


def test_runs_over_the_budget_are_refused_before_compiling(monkeypatch):
    def no_compiling(*args):
        raise AssertionError("compiled a run over the budget")

    monkeypatch.setattr(sim, "chunk_function", no_compiling)
    with pytest.raises(ValidationError, match=r"1000000-sample delay line needs an estimated .* GiB"):
        simulate(TABLE1, PAPER, SimulationSpec(delay_samples=10**6), np.zeros(10), load=LOAD)
    tiny = SimulationBudget(memory_gib=1e-6, time_s=600.0)
    with pytest.raises(ValidationError, match="over the budget of 1e-06 GiB and 10 min"):
        simulate(TABLE1, PAPER, SimulationSpec(), np.zeros(10), load=LOAD, budget=tiny)


def test_the_cost_model_covers_what_a_run_keeps():
    from seaopt.timedomain import sim_budget as budget

    spec = SimulationSpec(**QUIET)
    res = simulate(TABLE1, PAPER, spec, np.zeros(20_000), load=LOAD, progress=False, budget=None)
    kept = sum(v.nbytes for v in vars(res).values() if isinstance(v, np.ndarray))
    assert budget.run_cost(res.t.size, held=True).memory_bytes >= kept
    assert budget.run_cost(res.t.size).memory_bytes > budget.run_cost(res.t.size, held=True).memory_bytes
    # linear in both sizes: twice the samples, twice the arrays; the delay line costs stepping time
    assert budget.run_cost(2000).memory_bytes == 2 * budget.run_cost(1000).memory_bytes
    assert budget.run_cost(1000, 100).time_s > budget.run_cost(1000).time_s
    assert budget.compile_cost(1000).memory_gib > 0.3  # measured: +405 MiB for a 1000-sample line
    with pytest.raises(ValidationError, match="SimulationBudget.time_s"):
        budget.SimulationBudget(time_s=0.0)
