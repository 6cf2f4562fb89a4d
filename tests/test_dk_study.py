"""The D-K study: exact scenario check against an independent Pade route, sampled loop vs simulation.

One study with a single K step (``max_iter=1``: the unscaled H-infinity controller of the SEA's
robust-performance plant, about 10-20 s) is enough here: these tests check the *checks* (exact
scenario verdicts, sampled-loop eigenvalues, simulations, figures), which do not depend on how far the
D-K iteration went; the iteration itself is tested on the textbook example in ``test_dk.py``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from seaopt.loop.model import TABLE1, Load
from seaopt.plots.dk import dk_figures
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN
from seaopt.report.dk import dk_study_markdown
from seaopt.robust.dk_study import (
    _discretisation_lag,
    _plant_ss,
    controller_channels,
    discrete_controller,
    dk_study,
)


@pytest.fixture(scope="module")
def study_run():
    """The study and the progress lines it sent."""
    problem = load_problem("problems/paper.toml")
    lines: list[str] = []
    study = dk_study(problem, optimum=PREVIOUS_DESIGN, loads=3, max_iter=1, sim_duration_s=0.2,
                     progress=lines.append)
    return study, lines


@pytest.fixture(scope="module")
def study(study_run):
    return study_run[0]


def _pade_loop_abscissa(K: ct.StateSpace, load: Load, delay: float) -> float:
    """Largest real part of the closed loop with the delay as a 10th-order Pade block (independent route)."""
    G = ct.series(ct.ss(ct.tf(*ct.pade(delay, 10))), _plant_ss(TABLE1, load))
    Ky = ct.ss(K.A, K.B[:, 1:2], K.C, K.D[:, 1:2])
    return float(np.max(np.linalg.eigvals(ct.feedback(G, Ky, sign=1).A).real))


def test_robust_only_if_every_scenario_is_stable(study):
    assert study.robust == all(c.stable for c in study.scenarios)
    assert len(study.scenarios) == 4  # nominal + 3 loads
    for c in study.scenarios:
        assert c.stable == (c.spectral_abscissa < 0.0 and c.delay_margin_s > study.loop_delay_s)


@pytest.mark.parametrize("index", [1, 3])
def test_delay_margin_is_where_the_pade_loop_loses_stability(study, index):
    """0.9 DM: stable; 1.1 DM: unstable, with the delay realised by a 10th-order Pade block."""
    c = study.scenarios[index]
    assert math.isfinite(c.delay_margin_s)
    K, load = study.dk.controller, Load(I_l=c.I_l)
    assert _pade_loop_abscissa(K, load, 0.9 * c.delay_margin_s) < 0.0
    assert _pade_loop_abscissa(K, load, 1.1 * c.delay_margin_s) > 0.0


def test_ideal_simulations_agree_with_the_sampled_loop_eigenvalues(study):
    """A linear run (no friction, noise or limiter) stays bounded exactly when the sampled loop is stable."""
    radius = {(d.method, d.delay_samples): d.spectral_radius for d in study.discrete
              if d.I_l == study.scenarios[1].I_l}
    ideal = [s for s in study.simulations if s.label.startswith("ideal")]
    assert len(ideal) == 4
    for s in ideal:
        method = s.label.rsplit(", ", 1)[1]
        assert s.bounded == (radius[(method, s.delay_samples)] < 1.0), s


@pytest.mark.parametrize("omega", [300.0, 1000.0, 5000.0])
def test_discretisation_lag_of_a_first_order_controller(omega):
    """K_y = a/(s + a): its zoh image (1 - e^{-aT})/(z - e^{-aT}) and Tustin image by hand vs the helper."""
    a, Ts = 2000.0, 2.5e-4
    K = ct.ss([[-a]], [[0.0, a]], [[1.0]], [[0.0, 0.0]])
    z, e = np.exp(1j * omega * Ts), math.exp(-a * Ts)
    cont = a / (1j * omega + a)
    hand = {"zoh": (1 - e) / (z - e),
            "tustin": a / (2 / Ts * (z - 1) / (z + 1) + a)}
    for method, kd in hand.items():
        np.testing.assert_allclose(_discretisation_lag(K, Ts, omega, method), -np.angle(kd / cont) / omega,
                                   rtol=1e-9, atol=1e-15)
    assert _discretisation_lag(K, Ts, omega, "zoh") > 0.0  # a zoh image lags its continuous controller


def test_tustin_controller_keeps_the_dc_gain(study):
    K = study.dk.controller
    C = discrete_controller(K, study.Ts)
    dc = C.Cc @ np.linalg.solve(np.eye(C.order) - C.Ac, C.Bc) + C.Dc
    exact = controller_channels(K, np.array([0.0]))[:, 0].real
    np.testing.assert_allclose(dc[0], exact, rtol=1e-6, atol=1e-9)


def test_report_and_figures(study):
    text = dk_study_markdown(study)
    headings = ("## D-K iteration", "## Exact scenario check", "## Sampled loop", "## Nonlinear simulation")
    for heading in headings:
        assert heading in text
    d = study.to_dict()
    assert set(study.discretisation_lag_s) == {"tustin", "zoh"}
    assert d["robust"] == study.robust and len(d["simulations"]) == len(study.simulations) == 7
    assert study.nyquist_rad_s == pytest.approx(math.pi / 2.5e-4, rel=1e-12)
    assert set(study.effort_peaks_db) == {"mu", "previous", "PD only", "seaopt"}
    figs = dk_figures(study)
    assert set(figs) == {"mu_iterations", "controller_bode", "control_signal"}
    assert [len(f.axes) for f in figs.values()] == [1, 3, 1]


def test_progress_lines_in_order(study_run):
    """The D-K iteration's lines (threaded through ``sea_dk``), then one line per check and simulation."""
    study, lines = study_run
    it = study.dk.iterations[0]
    assert lines[:3] == [
        "D-K iteration 1/1: K step (SB10AD) and D step ...",
        f"D-K iteration 1/1: gamma {it.gamma:.4g}, mu peak {it.mu_peak:.4g}, {it.elapsed_s:.1f} s",
        f"D-K stopped: reached max_iter = 1; kept the controller of mu peak {it.mu_peak:.4g}"]
    checks = lines[3:]
    assert checks[0].startswith("D-K check: exact scenarios") and "nominal plant and 3 loads" in checks[0]
    assert checks[1].startswith("D-K check: sampled loop")
    assert [c.split(":")[1] for c in checks[2:]] == [f" simulation {i}/7" for i in range(1, 8)]
