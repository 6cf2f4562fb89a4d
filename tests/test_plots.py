"""Figures: every plot function runs headless, draws what it promises, and saves a PNG."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")  # the functions use the OO API; this only guards against a GUI default

from seaopt import plots  # noqa: E402
from seaopt.errors import SeaoptError, ValidationError  # noqa: E402
from seaopt.loop.model import log_spaced_loads  # noqa: E402
from seaopt.problem import load_problem  # noqa: E402
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN  # noqa: E402
from seaopt.tuning.guess import grid_guess  # noqa: E402
from seaopt.tuning.solve import Tuner  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LOADS = log_spaced_loads(0.04, 10.0, 3)


@pytest.fixture(scope="module")
def problem():
    return load_problem(ROOT / "problems" / "paper.toml")


@pytest.fixture(scope="module")
def tuned(problem):
    """One tuner, its damping-rule fit and the tuned result, shared by the module (~3 s)."""
    tuner = Tuner()
    return tuner.fit(problem), tuner.tune(problem)


def _is_png(path) -> bool:
    data = path.read_bytes()
    return len(data) > 1000 and data.startswith(PNG_SIGNATURE)


def _legend_texts(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_landscape_draws_start_optimum_and_boundaries(problem, tuned, tmp_path):
    fit, result = tuned
    guess = grid_guess(problem, fit, (6, 6))
    fig = plots.objective_landscape(problem, fit, result=result, guess=guess, shape=(12, 12))
    texts = " | ".join(_legend_texts(fig))
    for words in ("optimum", "initial guess", "phase margin ≥ 45 deg", "delay margin ≥ 1.25 ms",
                  "bandwidth of H_ry ≥ 40 rad/s", "≤ 15 dB", "stability", "infeasible", "grid point"):
        assert words in texts
    ax = fig.axes[0]
    points = {(round(x, 6), round(y, 6)) for line in ax.get_lines()
              for x, y in zip(line.get_xdata(), line.get_ydata(), strict=True)}
    assert (round(result.design.Kp, 6), round(result.design.wc, 6)) in points
    assert (round(result.initial_guess.Kp, 6), round(result.initial_guess.wc, 6)) in points
    assert ax.get_xlabel().startswith("proportional gain") and "[rad/s]" in ax.get_ylabel()
    assert problem.name in ax.get_title()
    assert _is_png(plots.save(fig, tmp_path / "landscape.png"))


def test_landscape_without_result(problem, tuned):
    fit, _ = tuned
    fig = plots.objective_landscape(problem, fit, shape=(8, 8))
    texts = " | ".join(_legend_texts(fig))
    assert "optimum" not in texts and "delay margin" in texts


@pytest.mark.parametrize("phase", [False, True])
def test_bode_family_lines(problem, phase, tmp_path):
    spec = problem.spec()
    designs = [REPORT_DESIGN, PREVIOUS_DESIGN]
    fig = plots.bode_family(spec, "H_ry", designs, LOADS, labels=["report", "previous"], phase=phase)
    mag = fig.axes[0]
    # one line per (design, load), then one nominal line per design
    assert len(mag.get_lines()) == len(designs) * len(LOADS) + len(designs)
    assert mag.get_xscale() == "log" and "[dB]" in mag.get_ylabel()
    assert fig.axes[-1].get_ylabel().startswith("load inertia")  # the I_l colour bar
    if phase:
        assert len(fig.axes[1].get_lines()) == len(mag.get_lines())
        assert "[deg]" in fig.axes[1].get_ylabel()
    texts = _legend_texts(fig)
    assert "report" in texts and "previous" in texts and any("nominal" in t for t in texts)
    assert _is_png(plots.save(fig, tmp_path / "bode.png"))


def test_bode_family_nominal_off_and_values(problem):
    spec = problem.spec()
    omega = np.geomspace(1.0, 1e4, 50)
    fig = plots.bode_family(spec, "H_dy", [REPORT_DESIGN], LOADS, omega, nominal=False)
    lines = fig.axes[0].get_lines()
    assert len(lines) == len(LOADS)
    from seaopt.loop.responses import frequency_response

    h = frequency_response(spec, "H_dy", REPORT_DESIGN, omega, LOADS[0])
    np.testing.assert_allclose(lines[0].get_ydata(), 20 * np.log10(np.abs(h)), rtol=1e-12)


def test_bode_family_rejects_bad_arguments(problem):
    spec = problem.spec()
    with pytest.raises(ValidationError, match="unknown map"):
        plots.bode_family(spec, "H_xx", [REPORT_DESIGN], LOADS)
    with pytest.raises(ValidationError, match="one label per design"):
        plots.bode_family(spec, "H_ry", [REPORT_DESIGN], LOADS, labels=["a", "b"])


def test_nyquist(problem, tmp_path):
    fig = plots.nyquist(problem.spec(), REPORT_DESIGN, LOADS)
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < -1.0 < 1.0 < x1 and y0 < -1.0 < 1.0 < y1  # unit circle and -1 in view
    assert max(x1 - x0, y1 - y0) < 10.0  # clipped around the origin, although |L| is huge at DC
    assert any("−1" in t for t in _legend_texts(fig))
    assert _is_png(plots.save(fig, tmp_path / "sub" / "nyquist"))  # suffix and directory added


def test_save_into_unwritable_location_raises(problem, tmp_path):
    fig = plots.bode_family(problem.spec(), "L", [REPORT_DESIGN], LOADS[:1])
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    with pytest.raises(SeaoptError, match="cannot write figure"):
        plots.save(fig, blocker / "fig.png")


def test_missing_matplotlib_is_a_clear_error(problem, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # import now raises ImportError
    with pytest.raises(SeaoptError, match=r"pip install seaopt\[plot\]"):
        plots.nyquist(problem.spec(), REPORT_DESIGN, LOADS)


def _imported_names(tree: ast.AST) -> list[str]:
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names += [node.module or ""] + [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            names += [a.name for a in node.names]
    return names


def test_plots_is_a_leaf():
    """matplotlib stays optional: no module imports plots at import time (the CLI does, lazily)."""
    for path in (ROOT / "seaopt").glob("*.py"):  # the package's modules outside seaopt/plots/
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        names = _imported_names(tree if path.name == "__init__.py" else ast.Module(body=top, type_ignores=[]))
        assert not any(n == "plots" or n.endswith(".plots") for n in names), path.name


def test_damping_rule_figure(tmp_path, tuned):
    from seaopt.loop.model import TABLE1, lumped_actuator

    fit, _ = tuned
    fig = plots.damping_rule(lumped_actuator(TABLE1), fit, points=41)
    top, bottom = fig.axes[:2]
    assert len(top.get_lines()) == 2  # exact and fit
    assert "fit error" in top.get_title()
    assert _is_png(plots.save(fig, tmp_path / "damping.png"))


def test_monte_carlo_histogram_has_a_panel_per_varying_goal(problem, tmp_path):
    from seaopt.loop.variants import ParameterBox
    from seaopt.robust.worst_case import monte_carlo

    box = ParameterBox.relative(problem.plant, {"k_b": 0.2, "I_m": 0.2})
    mc = monte_carlo(problem, PREVIOUS_DESIGN, box, n=30)
    fig = plots.monte_carlo_histogram(mc, "previous design")
    titles = [ax.get_title() for ax in fig.axes if ax.axison]
    varying = [g for g, v in mc.per_goal.items() if g != "stable" and np.ptp(v[np.isfinite(v)]) > 1e-9]
    assert titles == varying and "delay_margin_s" in titles
    assert "same in every sample: stable" in fig._suptitle.get_text()
    path = plots.save(fig, tmp_path / "mc.png")
    assert _is_png(path)
