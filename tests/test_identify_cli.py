"""``seaopt measure`` and ``seaopt identify``: from a simulated bench measurement to a tuned design."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

from seaopt.cli import main
from seaopt.evaluate import evaluate
from seaopt.loop.model import TABLE1
from seaopt.problem import load_problem

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
PAPER = PROBLEMS / "paper.toml"


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bench")
    locked, loaded = folder / "locked.csv", folder / "load.csv"
    assert _run(["measure", str(PAPER), "--out", str(locked), "--quiet"])[0] == 0
    rc = _run(["measure", str(PAPER), "--load", "0.3", "--out", str(loaded), "--seed", "1", "--quiet"])[0]
    assert rc == 0
    return folder, locked, loaded


def test_measure_writes_a_csv_that_says_how_to_identify_it(measured):
    _, locked, _ = measured
    head = locked.read_text().splitlines()[:3]
    assert head[0].startswith("# simulated by seaopt measure") and "--hold 0.00025" in head[1]
    assert head[2] == "omega,re,im,std"


def test_three_commands_from_data_to_a_tuned_design(measured, tmp_path):
    folder, _, loaded = measured
    rc, out, err = _run(["identify", f"{loaded}@0.3", "--hold", "2.5e-4", "--base", str(PAPER), "--out",
                         str(tmp_path), "--quiet"])
    assert rc == 0 and "lumped model: IDENTIFIED" in out
    # no data at the base's load 0.04: nothing to tune on the data, and the reason says which load
    assert not (tmp_path / "on_data.toml").exists() and "0.04" in err and "no on_data.toml" in err
    problem = load_problem(tmp_path / "identified.toml")
    for name in ("k_b", "I_m", "d_m"):
        assert_allclose(getattr(problem.plant, name), getattr(TABLE1, name), rtol=0.02)
    assert problem.requirements == load_problem(PAPER).requirements  # the base's other tables are kept
    record = json.loads((tmp_path / "identify.json").read_text())
    assert record["chosen"] == "lumped"
    assert len(record["fits"]["lumped"]["residuals"][0]["log_magnitude"]) > 100  # a residual per point
    assert (tmp_path / "bode.png").stat().st_size > 20_000
    assert set(problem.uncertainty.box.names) == {"k_b", "I_m", "d_m", "d_mg", "k_g"}  # +- 3 standard errors
    rc, out, _ = _run(["tune", str(tmp_path / "identified.toml"), "--json"])
    assert rc == 0
    result = json.loads(out)
    assert result["status"] == "optimal" and result["robust"]["status"] == "robust"
    # the design holds on the true plant, at the model-based optimum's objective (0.02994 s/rad) within 2 %
    design = result["design"]
    true = evaluate(load_problem(PAPER), Kp=design["Kp"], Kd=design["Kd"], wc=design["wc"], check=False)
    assert true.feasible, true.violated
    assert_allclose(result["objective"], 0.029939976, rtol=0.02)


def test_data_at_the_design_load_tune_on_the_data(tmp_path):
    # the three commands of the README's "tuning on the data": measure, identify, tune on_data.toml
    data = tmp_path / "bench.csv"
    assert _run(["measure", str(PAPER), "--load", "0.04", "--out", str(data), "--quiet"])[0] == 0
    rc, _, _ = _run(["identify", f"{data}@0.04", "--hold", "2.5e-4", "--base", str(PAPER), "--out",
                     str(tmp_path / "fit"), "--quiet"])
    assert rc == 0
    problem = load_problem(tmp_path / "fit" / "on_data.toml")
    assert problem.measured is not None and problem.measured.data[0].name.endswith("bench.csv")
    assert problem.requirements == load_problem(PAPER).requirements
    assert problem.loop_delay_s == 1.25e-4  # half the hold: the loop will be sampled as the data were
    rc, out, _ = _run(["tune", str(tmp_path / "fit" / "on_data.toml"), "--json"])
    result = json.loads(out)
    assert rc == 0 and result["status"] == "optimal"
    # the crossover and the bandwidth lie in the measured band; only the delay's phase crossovers do not
    assert all(o.endswith("rad/s") and "phase crossover" in o for o in result["measured"][0]["outside"])
    design = result["design"]
    true = evaluate(load_problem(PAPER), Kp=design["Kp"], Kd=design["Kd"], wc=design["wc"], check=False)
    assert true.feasible, true.violated
    # within 2 % of the true model's optimum behind the data's hold (half a sample, 0.125 ms): 0.032246
    assert_allclose(result["objective"], 0.0322462, rtol=0.02)


def test_a_locked_measurement_alone_writes_no_problem(measured, tmp_path):
    _, locked, _ = measured
    rc, out, _ = _run(["identify", f"{locked}@1e5", "--hold", "2.5e-4", "--out", str(tmp_path), "--quiet"])
    assert rc == 1 and "not seen" in out and "unseen direction" in out
    assert not (tmp_path / "identified.toml").exists()
    assert json.loads((tmp_path / "identify.json").read_text())["chosen"] is None
    rc, out, _ = _run(["identify", f"{locked}@1e5", "--hold", "2.5e-4", "--fix", "k_g=1e4", "--out",
                       str(tmp_path), "--quiet"])
    assert rc == 0 and load_problem(tmp_path / "identified.toml").plant.k_g == 1e4


def test_three_body_data_write_the_gear_as_a_variant(tmp_path):
    data = tmp_path / "gear.csv"
    assert _run(["measure", str(PAPER), "--three-body", "0.07885", "--load", "0.3", "--out", str(data),
                 "--quiet"])[0] == 0
    rc, out, _ = _run(["identify", f"{data}@0.3", "--hold", "2.5e-4", "--model", "both", "--starts", "8",
                       "--out", str(tmp_path), "--quiet"])
    assert rc == 0 and "lumped model: MISFIT" in out and "three_body model: IDENTIFIED" in out
    (variant,) = load_problem(tmp_path / "identified.toml").uncertainty.variants
    assert_allclose(variant.I_g, 0.07885, rtol=0.01)


@pytest.mark.parametrize(("argv", "names"), [
    (["identify", "missing.csv", "--out", "."], "missing.csv"),
    (["identify", "x.csv@heavy", "--out", "."], "@"),
    (["identify", "x.csv", "--fix", "k_g", "--out", "."], "--fix"),
    (["identify", "x.csv", "--hold", "-1", "--out", "."], "--hold"),
    (["measure", str(PAPER), "--load", "0", "--out", "x.csv"], "--load"),
    (["measure", str(PAPER), "--three-body", "1.0", "--out", "x.csv"], "--three-body"),
])
def test_bad_input_is_one_line_and_status_2(argv, names, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = _run(argv)
    assert rc == 2 and err.count("\n") == 1 and names in err


def test_a_bad_csv_names_its_column(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.csv").write_text("omega,re\n1,2\n")
    rc, _, err = _run(["identify", "bad.csv", "--out", "."])
    assert rc == 2 and "`mag_db and phase_deg, or re and im`" in err
