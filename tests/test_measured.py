"""Tuning on measured frequency responses (``[plant] frf``): the data route of every evaluator."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Tuner
from seaopt.cli import main
from seaopt.errors import ProblemFileError, ValidationError
from seaopt.evaluate import evaluate
from seaopt.identify.simulated import chirp_frf, quiet_spec
from seaopt.loop.frf_data import FRFData, write_frf_csv
from seaopt.loop.maps import MAPS
from seaopt.loop.measured import MeasuredPlant
from seaopt.loop.measured_systems import map_function
from seaopt.loop.model import Load, loaded_plant
from seaopt.loop.poly import polyval
from seaopt.loop.responses import frequency_response
from seaopt.loop.responses_cx import casadi_map
from seaopt.problem import load_problem
from seaopt.references import PREVIOUS_DESIGN

PAPER = Path(__file__).resolve().parents[1] / "problems" / "paper.toml"
TAU = 1.25e-4  # [s]: a lag the data carry and the model does not
OMEGA = np.geomspace(0.5, 5e3, 400)  # [rad/s]: 100 points per decade


@pytest.fixture(scope="module")
def paper():
    return load_problem(PAPER)


def _model_data(problem, lag: float = 0.0, I_l: float = 0.04) -> FRFData:
    """Noise-free responses of the problem's own model, behind a pure delay ``lag`` [s]."""
    num, den = loaded_plant(problem.spec().actuator, I_l, 0.0)
    s = 1j * OMEGA
    return FRFData(OMEGA, polyval(num, s) / polyval(den, s) * np.exp(-lag * s), I_l, name="model.csv")


def _on(problem, *data: FRFData):
    return dataclasses.replace(problem, measured=MeasuredPlant(tuple(data)))


@pytest.mark.parametrize("name", [m for m in MAPS if m != "H_qly"])
def test_the_maps_see_the_data_where_the_plant_enters(paper, name):
    # data = model behind TAU: on the data route every map equals the model's loop with delay TAU
    on_data = _on(paper, _model_data(paper, TAU))
    delayed = dataclasses.replace(paper, loop_delay_s=TAU)
    w = OMEGA[5:-5:7]
    load = paper.loads[0]
    got = frequency_response(on_data.spec(), name, PREVIOUS_DESIGN, w, load)
    want = frequency_response(delayed.spec(), name, PREVIOUS_DESIGN, w, load)
    assert_allclose(got, want, rtol=1e-10)  # measured points: exact; between them: R is constant here
    plain = frequency_response(paper.spec(), name, PREVIOUS_DESIGN, w, load)
    assert np.max(np.abs(got / plain - 1.0)) > 1e-3  # the data's lag is seen
    fn = casadi_map(on_data.spec(), name)
    re, im = fn(w, PREVIOUS_DESIGN.Kp, PREVIOUS_DESIGN.Kd, PREVIOUS_DESIGN.wc, load.I_l, load.d_l)
    assert_allclose(re.full().ravel() + 1j * im.full().ravel(), want, rtol=1e-9)  # the NLP's B-spline route


def test_the_python_control_route_closes_the_loop_around_the_data(paper):
    on_data = _on(paper, _model_data(paper, TAU))
    delayed = dataclasses.replace(paper, loop_delay_s=TAU)
    w = np.geomspace(1.0, 3e3, 57)
    for name in ("L", "H_ry", "S", "H_nu"):
        got = map_function(on_data.spec(), name, PREVIOUS_DESIGN, paper.loads[0])(w)
        want = frequency_response(delayed.spec(), name, PREVIOUS_DESIGN, w, paper.loads[0])
        # python-control's cubic spline of re and im through 100 points/decade: 1.6e-4 at the resonance
        assert_allclose(got, want, rtol=1e-3)


def test_h_qly_and_the_nominal_loop_stay_on_the_model(paper):
    on_data = _on(paper, _model_data(paper, TAU))
    w = OMEGA[::37]
    for name, load in (("H_qly", paper.loads[0]), ("H_ry", None)):
        assert_allclose(frequency_response(on_data.spec(), name, PREVIOUS_DESIGN, w, load),
                        frequency_response(paper.spec(), name, PREVIOUS_DESIGN, w, load), rtol=1e-13)


def test_tuning_on_data_tunes_for_what_the_data_show(paper):
    tuner = Tuner()
    on_data = tuner.tune(_on(paper, _model_data(paper, TAU)))
    delayed = tuner.tune(dataclasses.replace(paper, loop_delay_s=TAU))
    plain = tuner.tune(paper)
    assert on_data.status == "optimal" and delayed.status == "optimal"
    assert on_data.evaluation.check is not None and on_data.evaluation.check.agrees
    # the data carry the lag: their design has the delayed model's delay margin, not the plain one's
    # the binding level, met from above within the NLP's back-off of 1e-6 (the SQP lands on it)
    assert 1.25e-3 <= on_data.evaluation.scenarios[0].delay_margin_s <= 1.25e-3 * (1.0 + 2e-6)
    assert abs(on_data.design.wc / plain.design.wc - 1.0) > 0.05
    assert_allclose(on_data.objective, delayed.objective, rtol=0.02)


def test_simulated_chirp_tunes_within_two_percent_and_holds_on_the_true_plant(paper):
    # 200 s chirp of the paper actuator at its design load, default noise, no Coulomb friction: the
    # data carry the simulator's zero-order hold (Ts = 0.25 ms), so the model-based optimum to compare
    # with is the true model's behind half a sample
    data = chirp_frf(paper.plant, 0.04, spec=quiet_spec(), seed=0)
    result = Tuner().tune(_on(paper, data))
    assert result.status == "optimal", result.message
    reference = Tuner().tune(dataclasses.replace(paper, loop_delay_s=0.5 * quiet_spec().Ts))
    assert abs(result.objective / reference.objective - 1.0) <= 0.02
    true = evaluate(paper, result.design, check=False)  # the true (continuous) plant
    assert true.feasible and true.scenarios[0].delay_margin_s >= 1.25e-3


def test_the_text_states_the_band_and_what_the_model_stands_for(paper):
    from seaopt.report.text import evaluation_text

    ev = evaluate(_on(paper, _model_data(paper)), PREVIOUS_DESIGN, check=False)
    assert len(ev.coverage) == 1 and ev.coverage[0].band == (OMEGA[0], OMEGA[-1])
    assert_allclose(ev.coverage[0].points_per_decade, (100.0, 100.0), rtol=1e-2)
    text = evaluation_text(ev)
    assert "measured plant" in text and "fitted model's" in text and "0.5 .. 5000" in text


def test_a_crossing_beyond_the_band_is_named(paper):
    narrow = FRFData(OMEGA[:150], _model_data(paper).response[:150], 0.04, name="narrow.csv")
    ev = evaluate(_on(paper, narrow), PREVIOUS_DESIGN, check=False)
    assert any("gain crossover" in o for o in ev.coverage[0].outside)


def _write(path: Path, data: FRFData) -> Path:
    write_frf_csv(data, path)
    return path


def _problem_text(frf: str, loads: str = "") -> str:
    text = PAPER.read_text()
    text = text.replace("[plant]", f"[plant]\nfrf = [{frf}]", 1)
    start, end = text.index("[loads]"), text.index("[controller]")
    return text[:start] + loads + text[end:]


def test_a_problem_file_reads_frf_relative_to_itself(paper, tmp_path):
    (tmp_path / "data").mkdir()
    _write(tmp_path / "data" / "a.csv", _model_data(paper, TAU))
    (tmp_path / "p.toml").write_text(_problem_text('"data/a.csv@0.04"'))
    problem = load_problem(tmp_path / "p.toml")
    assert problem.loads == (Load(I_l=0.04),) and problem.measured is not None
    assert_allclose(problem.measured.data[0].response, _model_data(paper, TAU).response, rtol=1e-15)


@pytest.mark.parametrize(("frf", "loads", "error", "words"), [
    ('"a.csv@0.04", "b.csv@0.04"', "", ValidationError, "same load"),
    ('"a.csv@0.04"', "[loads]\nI_l = [0.04, 1.0]\n\n", ValidationError, "every load needs a measured"),
    ('"a.csv@0.04", "b.csv@1.0"', "[loads]\nI_l = [0.04]\n\n", ValidationError, "missing 1 kg m"),
    ('"missing.csv@0.04"', "", ProblemFileError, "missing.csv"),
    ('"a.csv@heavy"', "", ProblemFileError, "the load after @"),
    ("3", "", ProblemFileError, "`plant.frf` must be a list"),
])
def test_bad_frf_is_a_one_line_error(paper, tmp_path, frf, loads, error, words):
    _write(tmp_path / "a.csv", _model_data(paper))
    _write(tmp_path / "b.csv", _model_data(paper))
    (tmp_path / "p.toml").write_text(_problem_text(frf, loads))
    with pytest.raises(error, match=words) as info:
        load_problem(tmp_path / "p.toml")
    assert "\n" not in str(info.value)


def test_the_cli_refuses_bad_frf_with_status_2(paper, tmp_path):
    (tmp_path / "p.toml").write_text(_problem_text('"nothing.csv@0.04"'))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["tune", str(tmp_path / "p.toml")])
    assert rc == 2 and "nothing.csv" in err.getvalue() and err.getvalue().count("\n") == 1


def test_a_load_without_data_has_no_correction(paper):
    spec = _on(paper, _model_data(paper)).spec()
    with pytest.raises(ValidationError, match="no measured response"):
        frequency_response(spec, "L", PREVIOUS_DESIGN, OMEGA[:3], Load(I_l=1.0))
    re, _ = casadi_map(spec, "L")(10.0, 1.0, 0.01, 100.0, 1.0, 0.0)
    assert math.isnan(float(re))  # the NLP never asks (its loads are the measured ones)
    assert isinstance(ca.DM(re), ca.DM)


def test_the_nlp_and_the_exact_check_interpolate_alike(paper):
    # noisy data: scipy's not-a-knot cubic (exact check) and CasADi's bspline (NLP) are one function
    data = chirp_frf(paper.plant, 0.04, spec=quiet_spec(), seed=3)
    correction = _on(paper, data).spec().correction
    w = np.geomspace(data.omega[0] / 3.0, data.omega[-1] * 3.0, 5001)  # between points, and beyond
    wx, lx = ca.SX.sym("w"), ca.SX.sym("I_l")
    r = correction.cx(wx, lx)
    fn = ca.Function("R", [wx, lx], [r.re, r.im])
    re, im = fn(ca.DM(w).T, 0.04)
    assert_allclose(re.full().ravel() + 1j * im.full().ravel(), correction.at(w, 0.04), rtol=1e-10)


def test_the_report_refuses_a_measured_problem_in_one_line(tmp_path):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["report", str(PAPER.parent / "measured.toml"), "--out", str(tmp_path / "r")])
    assert rc == 2 and "`plant.frf`" in err.getvalue() and err.getvalue().count("\n") == 1


def test_the_bundled_measured_problem_tunes_on_its_data():
    problem = load_problem(PAPER.parent / "measured.toml")
    result = Tuner().tune(problem)
    assert result.status == "optimal" and problem.measured is not None
    # 0.05 % from the true model's optimum behind the data's hold (0.0322462 s/rad)
    assert_allclose(result.objective, 0.0322462, rtol=0.005)
    assert evaluate(load_problem(PAPER), result.design, check=False).feasible  # the true plant
