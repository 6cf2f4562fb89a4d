"""Chirp FRF estimates, step metrics, the time-domain figures and ``seaopt simulate``.

Measured (lumped plant, 4 kHz, no noise/friction/saturation/delay, chirp 1 -> 50 Hz over
20 s, I_l = 0.04 kg m^2, the tuned design): H1 estimate vs. continuous H_ry, coherence
> 0.999 everywhere; largest error 0.48 dB / 3.1 deg (at the sweep's ends, 45-50 Hz), 0.07 dB /
1.2 deg over 5 ... 45 Hz.
"""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from seaopt.cli import main
from seaopt.errors import ValidationError
from seaopt.loop.controller import Design
from seaopt.plots import save
from seaopt.plots.time import frf_overlay, time_window
from seaopt.problem import load_problem
from seaopt.timedomain.experiments import (
    chirp_experiment,
    comparison_designs,
    frf_coherence,
    frf_error,
    frf_estimate,
    ideal_spec,
    linear_spec,
    smallest_load,
    step_experiment,
    window,
)
from seaopt.timedomain.sampled_loop import discrete_loop
from seaopt.timedomain.simulate import SimulationSpec

PAPER = Path(__file__).parent.parent / "problems" / "paper.toml"
OPTIMUM = Design(Kp=4.6234, Kd=0.02377, wc=542.25)  # the tuned optimum of paper.toml
BAND = (1.0, 50.0)


@pytest.fixture(scope="module")
def problem():
    return load_problem(PAPER)


@pytest.fixture(scope="module")
def linear_run(problem):
    spec = ideal_spec(SimulationSpec())
    return chirp_experiment(problem, {"lin": (OPTIMUM, None)}, spec, duration=20.0, band_hz=BAND)["lin"]


def test_frf_estimate_matches_h_ry(problem, linear_run):
    w, H = frf_estimate(linear_run, band_hz=BAND)
    w2, coh = frf_coherence(linear_run, band_hz=BAND)
    assert np.array_equal(w, w2)
    assert w.min() >= 2 * math.pi * BAND[0] and w.max() <= 2 * math.pi * BAND[1]
    good = coh > 0.99
    assert good.mean() > 0.95
    err = frf_error(w, H, problem.spec(), OPTIMUM, smallest_load(problem), mask=good)
    assert err["max_mag_error_db"] < 1.0 and err["max_phase_error_deg"] < 10.0
    inner = good & (w > 2 * math.pi * 5.0) & (w < 2 * math.pi * 45.0)
    err = frf_error(w, H, problem.spec(), OPTIMUM, smallest_load(problem), mask=inner)
    assert err["max_mag_error_db"] < 0.2 and err["max_phase_error_deg"] < 3.0


def test_step_metrics_sensible(problem):
    st = step_experiment(problem, OPTIMUM, SimulationSpec(), seed=1)
    for m in (st.reference, st.disturbance):
        assert all(math.isfinite(v) for v in (m.overshoot_pct, m.settling_time_s, m.steady_state_error))
    assert 0.0 <= st.reference.overshoot_pct < 20.0
    assert 0.0 < st.reference.settling_time_s < 0.5
    assert abs(st.reference.steady_state_error) < 0.5  # loaded DC gain ~0.975 of a 10 N m step
    assert 0.0 < st.disturbance.overshoot_pct < 50.0  # the DOB rejects the input disturbance
    assert abs(st.disturbance.steady_state_error) < 0.1


def test_figures_write_pngs(problem, linear_run, tmp_path):
    spec = SimulationSpec(delay_samples=2)
    runs = chirp_experiment(problem, comparison_designs(OPTIMUM, spec), spec, duration=4.0, band_hz=BAND)
    assert list(runs) == ["seaopt", "previous", "PD only", "ideal"]
    fig = time_window(runs, 1.0, 1.5)
    assert len(fig.axes) == 4
    w, H = frf_estimate(linear_run, band_hz=BAND)
    exact = discrete_loop(problem, OPTIMUM, spec, smallest_load(problem)).response("H_ry", w)
    fig2 = frf_overlay(w, H, problem.spec(), OPTIMUM, smallest_load(problem), 2 * spec.Ts,
                       models={"exact discrete": exact})
    assert len(fig2.axes[0].get_lines()) == 4  # estimate, two continuous curves, the discrete model
    with pytest.raises(ValidationError, match="shape"):
        frf_overlay(w, H, problem.spec(), OPTIMUM, None, 0.0, models={"bad": exact[:-1]})
    for f, name in ((fig, "window.png"), (fig2, "frf.png")):
        p = save(f, tmp_path / name)
        assert p.stat().st_size > 1000


def test_cli_simulate(tmp_path, capsys):
    out = tmp_path / "sim"
    rc = main(["simulate", str(PAPER), "--kp", "4.6234", "--wc", "542.25", "--duration", "5",
               "--delay-samples", "1", "--out", str(out)])
    stdout, _ = capsys.readouterr()
    assert rc == 0
    assert "seaopt" in stdout and "PD only" in stdout
    for name in ("chirp_window.png", "frf.png"):
        assert (out / name).stat().st_size > 1000
    data = json.loads((out / "simulate.json").read_text())
    assert set(data["controllers"]) == {"seaopt", "previous", "PD only", "ideal"}
    assert data["controllers"]["seaopt"]["delay_s"] == pytest.approx(2.5e-4)


def test_cli_simulate_reports_a_diverged_loop(tmp_path, capsys):
    """10 samples (2.5 ms) of delay destabilise three of the four loops: said once, no absurd metric."""
    rc = main(["simulate", str(PAPER), "--kp", "4.6234", "--wc", "542.25", "--duration", "1",
               "--delay-samples", "10", "--out", str(tmp_path), "--quiet"])
    stdout, err = capsys.readouterr()
    assert rc == 1
    line, = err.splitlines()
    assert line.startswith("seaopt: the closed loop diverged for seaopt (its chirp run at t = ")
    assert "previous (its chirp run" in line and "PD only (its chirp run" in line and "ideal" not in line
    rows = {r.split()[0]: r for r in stdout.splitlines()[2:]}
    for name in ("seaopt", "previous", "PD"):
        assert "diverged (its chirp run at t = " in rows[name]
    assert "diverged" not in rows["ideal"]  # no delay: the ideal loop is stable
    numbers = []
    for token in " ".join(stdout.splitlines()[2:]).split():
        with contextlib.suppress(ValueError):
            numbers.append(abs(float(token)))
    assert numbers and max(numbers) < 1e3  # times and the ideal loop's metrics only
    data = json.loads((tmp_path / "simulate.json").read_text())
    assert data["diverged"] is True
    seaopt = data["controllers"]["seaopt"]
    assert [d["run"] for d in seaopt["diverged"]] == ["chirp", "reference step", "disturbance step"]
    assert seaopt["step_reference"] == {"overshoot_pct": None, "settling_time_s": None,
                                        "steady_state_error": None}
    assert seaopt["frf_error"] is None and data["controllers"]["ideal"]["diverged"] == []
    assert (tmp_path / "chirp_window.png").exists() and not (tmp_path / "frf.png").exists()


def test_chirp_experiment_progress_and_budget(problem):
    lines: list[str] = []
    spec = ideal_spec(SimulationSpec())
    chirp_experiment(problem, {"a": (OPTIMUM, None), "b": (OPTIMUM, None)}, spec, duration=0.5,
                     progress=lines.append)
    assert lines == ["chirp 1/2: a (2000 samples) ...", "chirp 2/2: b (2000 samples) ..."]
    with pytest.raises(ValidationError, match=r"chirp experiment of 4 runs of .* over the budget"):
        chirp_experiment(problem, comparison_designs(OPTIMUM, spec), spec, duration=1e9)  # 29 TiB before


def test_cli_simulate_bad_file(tmp_path, capsys):
    rc = main(["simulate", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")])
    _, err = capsys.readouterr()
    assert rc == 2
    assert err.startswith("seaopt: error:") and err.count("\n") == 1


def test_window_keeps_the_samples_of_the_run(linear_run):
    cut = window(linear_run, 1.0, 1.5)
    keep = (linear_run.t >= 1.0 - 1e-12) & (linear_run.t <= 1.5 + 1e-12)
    assert cut.t.size == np.count_nonzero(keep) == 2001
    for name in ("t", "r", "y", "y_m", "u", "tau_m", "friction", "dq_m", "dq_l"):
        np.testing.assert_array_equal(getattr(cut, name), getattr(linear_run, name)[keep])
    assert cut.spec is linear_run.spec
    with pytest.raises(ValidationError, match="fewer than 2"):
        window(linear_run, 30.0, 31.0)


def test_linear_spec_keeps_the_delays():
    spec = SimulationSpec(delay_samples=2, computation_delay_s=1e-4, torque_limit=50.0)
    lin, ideal = linear_spec(spec), ideal_spec(spec)
    assert (lin.friction, lin.input_noise_var, lin.measurement_noise_var) == ("none", 0.0, 0.0)
    assert (lin.delay_samples, lin.computation_delay_s, lin.torque_limit) == (2, 1e-4, 50.0)
    assert (ideal.delay_samples, ideal.computation_delay_s) == (0, 0.0)
