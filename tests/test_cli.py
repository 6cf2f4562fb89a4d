"""``seaopt evaluate`` run in-process through :func:`seaopt.cli.main`, and once as a console script."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

import seaopt.cli as cli
import seaopt.cli.commands as cli_commands
import seaopt.cli.progress as cli_progress
from seaopt.cli import Progress, main
from seaopt.errors import ValidationError
from seaopt.evaluate import evaluate
from seaopt.loop.damping import kd_for_damping
from seaopt.loop.model import TABLE1, lumped_actuator
from seaopt.problem import load_problem

PAPER = Path(__file__).parent.parent / "problems" / "paper.toml"
# report: the previous H-infinity design K_p = 3, K_d = 0.019, w_c = 105.4
HINF = ["--kp", "3", "--kd", "0.019", "--wc", "105.4"]

SCENARIO_KEYS = {
    "I_l", "stable", "dc_gain", "bandwidth", "w0db", "phase_margin_deg", "delay_margin_s",
    "gain_margin_db", "effort_nominal_db", "objective",
}


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def hinf_json():
    rc, out, err = _run(["evaluate", str(PAPER), *HINF, "--json"])
    assert rc == 1 and err == ""  # the previous design misses bandwidth_min on paper.toml
    return json.loads(out)


@pytest.fixture(scope="module")
def rule_json():
    rc, out, err = _run(["evaluate", str(PAPER), "--kp", "3", "--wc", "105.4", "--kd-rule", "exact",
                         "--json"])
    assert rc == 1 and err == ""  # bandwidth_min again
    return json.loads(out)


def test_table_output(capsys):
    rc = main(["evaluate", str(PAPER), *HINF])
    out, err = capsys.readouterr()
    assert rc == 1  # bandwidth_min is violated (the table says so)
    assert "VIOLATED: bandwidth_min" in out
    assert err == ""
    assert "bandwidth" in out
    assert "paper" in out and "given" in out
    # the one scenario row starts with the load inertia of problems/paper.toml
    rows = [line.split() for line in out.splitlines()]
    assert any(row and row[0] == "0.04" for row in rows)


def test_json_structure(hinf_json):
    data = hinf_json
    assert data["design"] == {"Kp": 3.0, "Kd": 0.019, "wc": 105.4}
    assert data["kd_source"] == "given"
    assert data["problem"] == "paper"
    assert isinstance(data["scenarios"], list) and len(data["scenarios"]) == 1
    scen = data["scenarios"][0]
    assert SCENARIO_KEYS <= set(scen)
    assert scen["I_l"] == 0.04
    assert scen["stable"] is True
    assert isinstance(data["requirements"], list)
    names = {r["name"] for r in data["requirements"]}
    assert {"stable", "phase_margin_deg", "delay_margin_s", "bandwidth_min", "effort_max_db"} <= names
    for req in data["requirements"]:
        assert {"limit", "value", "holds"} <= set(req)
        assert isinstance(req["holds"], bool)
    assert data["feasible"] is all(r["holds"] for r in data["requirements"])


def test_json_requirement_limits_are_the_reports(hinf_json):
    limits = {r["name"]: r["limit"] for r in hinf_json["requirements"]}
    # formulation.md section 5
    assert limits["phase_margin_deg"] == 45.0
    assert limits["delay_margin_s"] == 1.25e-3
    assert limits["bandwidth_min"] == 40.0
    assert limits["effort_max_db"] == 15.0


def test_json_matches_library_evaluate(hinf_json):
    ev = evaluate(load_problem(PAPER), Kp=3.0, Kd=0.019, wc=105.4)
    scen, m = hinf_json["scenarios"][0], ev.scenarios[0]
    for key in ["dc_gain", "bandwidth", "w0db", "phase_margin_deg", "delay_margin_s", "effort_nominal_db",
                "objective"]:
        assert_allclose(scen[key], getattr(m, key), rtol=1e-15, atol=0.0)
    assert scen["gain_margin_db"] == ("inf" if math.isinf(m.gain_margin_db) else m.gain_margin_db)
    assert [r["holds"] for r in hinf_json["requirements"]] == [r.holds for r in ev.requirements]


def test_json_values_are_sane(hinf_json):
    scen = hinf_json["scenarios"][0]
    for key in ["bandwidth", "w0db", "phase_margin_deg", "delay_margin_s", "objective"]:
        assert isinstance(scen[key], float) and scen[key] > 0.0
    assert 0.0 < scen["phase_margin_deg"] <= 180.0


def test_kd_from_damping_rule(rule_json):
    assert rule_json["kd_source"] == "damping rule"
    kd = rule_json["design"]["Kd"]
    # formulation.md section 5: K_d(3) = 0.0197 (report: 0.019)
    assert_allclose(kd, 0.0197, rtol=1e-3, atol=0.0)
    assert_allclose(kd, kd_for_damping(lumped_actuator(TABLE1), 3.0), rtol=1e-15, atol=0.0)


def test_table_names_damping_rule(capsys):
    assert main(["evaluate", str(PAPER), "--kp", "3", "--wc", "105.4"]) == 1  # bandwidth_min violated
    assert "damping-rule fit" in capsys.readouterr().out  # the rule tune uses, by default


def _bad_file(tmp_path: Path) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(PAPER.read_text(encoding="utf-8") + "\n[solver]\nmax_iter = 3\n", encoding="utf-8")
    return path


def _empty_loads(tmp_path: Path) -> Path:
    path = tmp_path / "empty.toml"
    text = PAPER.read_text(encoding="utf-8").replace("I_l = [0.04]", "I_l = []")
    path.write_text(text, encoding="utf-8")
    return path


ERRORS = [
    # (id, make problem path, extra arguments, substring of the message)
    ("missing-file", lambda tmp: tmp / "missing.toml", ["--kp", "3", "--wc", "105.4"], "not found"),
    ("bad-problem-file", _bad_file, ["--kp", "3", "--wc", "105.4"], "solver"),
    ("negative-wc", lambda tmp: PAPER, ["--kp", "3", "--kd", "0.019", "--wc", "-1"], "--wc"),
    ("nan-wc", lambda tmp: PAPER, ["--kp", "3", "--kd", "0.019", "--wc", "nan"], "--wc"),
    ("negative-wc-rule", lambda tmp: PAPER, ["--kp", "3", "--wc", "-1"], "--wc"),
    ("nan-kd", lambda tmp: PAPER, ["--kp", "3", "--kd", "nan", "--wc", "105.4"], "--kd"),
    ("negative-kp", lambda tmp: PAPER, ["--kp", "-3", "--wc", "105.4"], "--kp: `design.Kp` must be"),
    ("missing-wc", lambda tmp: PAPER, ["--kp", "3"], "--wc"),
    ("kp-beyond-its-range", lambda tmp: PAPER, ["--kp", "1e6", "--wc", "105.4", "--kd-rule", "exact"],
     "--kp: `design.Kp`"),
    ("outside-the-fit", lambda tmp: PAPER, ["--kp", "500", "--wc", "105.4"], "damping-rule fit's range"),
    ("empty-load-list", _empty_loads, ["--kp", "3", "--wc", "105.4"], "loads"),
    ("overflowing-wc", lambda tmp: PAPER, ["--kp", "3", "--kd", "0.019", "--wc", "1e200"], "wc"),
]


@pytest.mark.parametrize(("make", "args", "phrase"), [e[1:] for e in ERRORS], ids=[e[0] for e in ERRORS])
def test_error_paths(tmp_path, capsys, make, args, phrase):
    rc = main(["evaluate", str(make(tmp_path)), *args])
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("seaopt: error:")
    assert "Traceback" not in err
    assert phrase in lines[0]


FEASIBLE = ["--kp", "4", "--wc", "450"]  # K_d from the rule; every requirement of paper.toml with slack


def test_evaluate_exit_status_follows_the_verdicts(monkeypatch):
    rc, out, err = _run(["evaluate", str(PAPER), *FEASIBLE, "--json"])
    assert rc == 0 and err == "" and json.loads(out)["feasible"] is True
    rc, out, _ = _run(["evaluate", str(PAPER), *HINF, "--no-check", "--json"])
    data = json.loads(out)
    assert rc == 1 and data["feasible"] is False and data["check"] is None  # violated, checked or not

    real = cli_commands.evaluate

    def disagreeing(*args, **kwargs):
        ev = real(*args, **kwargs)
        return dataclasses.replace(ev, check=dataclasses.replace(ev.check, agrees=False))

    monkeypatch.setattr(cli_commands, "evaluate", disagreeing)
    rc, out, _ = _run(["evaluate", str(PAPER), *FEASIBLE, "--json"])
    data = json.loads(out)
    assert rc == 1 and data["feasible"] is True and data["check"]["agrees"] is False


def test_exit_status_is_documented():
    for argv in ([], ["evaluate"], ["tune"], ["simulate"], ["mu"], ["report"]):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as stop:
            main([*argv, "--help"])
        assert stop.value.code == 0
        text = " ".join(out.getvalue().split())
        assert "exit status: 0 done" in text, argv
        assert "1 a requirement is violated" in text and "2 bad input" in text


SIM = ["simulate", str(PAPER), "--kp", "4.6234", "--wc", "542.25"]
BAD_ARGUMENTS = [
    # (id, arguments after the problem, phrase of the one-line message)
    ("seed-negative", ["--seed", "-1"], "argument --seed: must be an integer in [0, 4294967295], got '-1'"),
    ("seed-2**32", ["--seed", str(2**32)], "argument --seed: must be an integer in [0, 4294967295]"),
    ("seed-text", ["--seed", "x"], "argument --seed: must be an integer"),
    ("duration-zero", ["--duration", "0"], "argument --duration: must be a finite number >= 0.01 s"),
    ("duration-nan", ["--duration", "nan"], "argument --duration: must be a finite number >= 0.01 s"),
    ("duration-inf", ["--duration", "inf"], "argument --duration: must be a finite number"),
    ("delay-negative", ["--delay-samples", "-1"], "argument --delay-samples: must be an integer in [0, "),
    ("delay-fraction", ["--delay-samples", "1.5"], "argument --delay-samples: must be an integer"),
    ("kp-negative", ["--kp", "-1"], "--kp: `design.Kp` must be"),
    ("wc-too-large", ["--wc", "1e8"], "--wc: `design.wc` must be"),
    ("wc-nan", ["--wc", "nan"], "argument --wc: must be a finite number (design.wc is in [1e-3, 1e6] rad/s), "
                                "got 'nan'"),
    ("wc-above-nyquist", ["--wc", "2e4"], "--wc must be below pi / Ts = 12566 rad/s"),
    ("unknown-option", ["--sed", "1"], "unrecognized arguments: --sed 1"),
]


@pytest.mark.parametrize(("args", "phrase"), [b[1:] for b in BAD_ARGUMENTS],
                         ids=[b[0] for b in BAD_ARGUMENTS])
def test_simulate_arguments_are_validated_in_one_line(tmp_path, args, phrase):
    rc, out, err = _run([*SIM, "--out", str(tmp_path / "o"), *args])
    assert rc == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("seaopt: error:"), err
    assert phrase in lines[0]
    assert not (tmp_path / "o").exists()  # refused before anything was written


@pytest.mark.parametrize(("args", "phrase"), [
    (["--duration", "1e9"], "it fits with --duration at most 1"),
    (["--delay-samples", "1000000"], "it fits with --delay-samples at most 1"),
    (["--duration", "1e6", "--delay-samples", "100000"], "--duration at most"),
])
def test_simulate_over_the_budget_is_refused_with_the_estimate(tmp_path, args, phrase):
    start = time.perf_counter()
    rc, out, err = _run([*SIM, "--out", str(tmp_path / "o"), *args])
    assert time.perf_counter() - start < 10.0  # refused up front: nothing allocated, nothing compiled
    assert rc == 2 and out == ""
    line, = err.splitlines()
    assert "needs an estimated" in line and " GiB and " in line
    assert "over the budget of 2 GiB and 10 min" in line
    assert phrase in line


def test_largest_within_the_budget_is_accepted():
    """The limit the refusal names is itself within the budget (and one step beyond is not)."""
    longest, deepest = cli.simulate_limits(1e9, 0)[0], cli.simulate_limits(200.0, 10**6)[1]
    assert 300.0 < longest < 1e9 and 100 < deepest < 10**6
    cli.check_simulate_budget(longest, 0)
    cli.check_simulate_budget(200.0, int(deepest))
    with pytest.raises(ValidationError, match="budget"):
        cli.check_simulate_budget(200.0, int(deepest) + 1)


# --------------------------------------------------------------------------- stage lines

def _lines(err: str) -> list[str]:
    """The stage lines of ``err`` (without the heartbeat's repetitions of a slow stage)."""
    return [line for line in err.splitlines() if line.startswith("[") and "] still: " not in line]


def test_progress_holds_back_the_lines_of_quick_work(capsys):
    with Progress(after_s=60.0) as progress:
        progress("stage one ...")
        progress.done("wrote x")
    assert capsys.readouterr().err.splitlines() == ["[  0.0 s] wrote x"]  # the final line only


def test_progress_shows_held_lines_with_their_times_once_slow(capsys):
    with Progress(after_s=0.2, heartbeat_s=60.0) as progress:
        progress("stage one ...")
        time.sleep(0.5)  # the watcher shows the held line at 0.2 s
        shown = capsys.readouterr().err
        progress("stage two ...")
    assert shown == "[  0.0 s] stage one ...\n"
    assert capsys.readouterr().err.endswith("s] stage two ...\n")


def test_progress_repeats_a_long_silent_stage(capsys):
    with Progress(after_s=0.0, heartbeat_s=0.3) as progress:
        progress("long stage ...")
        time.sleep(1.0)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].endswith("] long stage ...")
    assert len(lines) >= 2 and all(x.endswith("] still: long stage ...") for x in lines[1:])


def test_progress_quiet_prints_nothing(capsys):
    with Progress(quiet=True, after_s=0.0) as progress:
        progress("stage ...")
        progress.done("wrote x")
    assert capsys.readouterr().err == ""


def test_tune_stage_lines_and_quiet(monkeypatch):
    monkeypatch.setattr(cli_progress, "PROGRESS_AFTER_S", 0.0)  # as if tune had taken longer than 2 s
    rc, out, err = _run(["tune", str(PAPER)])
    assert rc == 0 and "seaopt" in out
    lines = _lines(err)
    assert "grid guess, NLP solve, exact check, python-control cross-check" in lines[0]
    assert "optimal" in lines[1] and "iterations of sqpmethod+qpoases (rule)" in lines[1]
    for quiet in (["--quiet"], ["--json"]):
        rc, _, err = _run(["tune", str(PAPER), *quiet])
        assert rc == 0 and err == ""


@pytest.mark.parametrize("solver, name", [("sqpmethod", "sqpmethod+qpoases"), ("ipopt", "ipopt")])
def test_tune_solver_choice(solver, name):
    rc, out, _ = _run(["tune", str(PAPER), "--solver", solver, "--json"])
    data = json.loads(out)
    assert rc == 0 and data["status"] == "optimal"
    assert data["solver"]["name"] == f"{name} (rule)"


def test_tune_refuses_an_unknown_solver():
    rc, _, err = _run(["tune", str(PAPER), "--solver", "snopt"])
    assert rc == 2 and "--solver" in err and "sqpmethod" in err and len(err.strip().splitlines()) == 1


def test_simulate_stage_lines(tmp_path, monkeypatch):
    monkeypatch.setattr(cli_progress, "PROGRESS_AFTER_S", 0.0)
    rc, _, err = _run([*SIM, "--duration", "2", "--out", str(tmp_path)])
    assert rc == 0
    text = "\n".join(_lines(err))
    for stage in ("chirp 1/4: seaopt (8000 samples)", "chirp 4/4: ideal", "steps and FRF 3/4: PD only",
                  "figures and simulate.json", "saved"):
        assert stage in text
    rc, _, err = _run([*SIM, "--duration", "2", "--out", str(tmp_path), "--quiet"])
    assert rc == 0 and err == ""


def _console_script() -> str:
    candidate = Path(sys.executable).parent / "seaopt"
    if candidate.is_file():
        return str(candidate)
    found = shutil.which("seaopt")
    assert found is not None, "the seaopt console script is not installed"
    return found


def test_console_script_exits_2_on_missing_file(tmp_path):
    proc = subprocess.run(
        [_console_script(), "evaluate", str(tmp_path / "missing.toml"), "--kp", "3", "--wc", "105.4"],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("seaopt: error:") and "not found" in lines[0]


# --------------------------------------------------------------------------- seaopt tune

@pytest.fixture(scope="module")
def tune_json():
    rc, out, err = _run(["tune", str(PAPER), "--json"])
    assert rc == 0, err
    return json.loads(out)


def test_tune_json_keys(tune_json):
    assert tune_json["status"] == "optimal"
    assert set(tune_json["design"]) == {"Kp", "Kd", "wc"}
    assert {"name", "iterations", "build_s", "solve_s"} <= set(tune_json["solver"])
    assert {"Kp", "wc", "objective"} <= set(tune_json["initial_guess"])
    assert tune_json["check"]["agrees"] is True
    assert isinstance(tune_json["check"]["max_discrepancy"], float)
    assert SCENARIO_KEYS <= set(tune_json["scenarios"][0])
    assert all(r["holds"] for r in tune_json["requirements"])
    assert set(tune_json["comparison"]) == {"report", "previous H-inf", "seaopt"}
    assert tune_json["comparison"]["report"]["feasible"] is False


def test_tune_table_has_the_comparison(capsys):
    rc = main(["tune", str(PAPER)])
    out = capsys.readouterr().out
    assert rc == 0
    for label in ("report", "previous H-inf", "seaopt", "OPTIMAL", "Solve_Succeeded", "initial guess"):
        assert label in out


def test_tune_infeasible_exits_1(tmp_path):
    text = PAPER.read_text().replace("delay_margin_s = 1.25e-3", "delay_margin_s = 10.0e-3")
    text = text.replace("bandwidth_min = 40.0", "bandwidth_min = 300.0")
    bad = tmp_path / "infeasible.toml"
    bad.write_text(text)
    rc, out, err = _run(["tune", str(bad), "--json"])
    assert rc == 1
    data = json.loads(out)
    assert data["status"] == "infeasible"
    assert {"delay_margin_s", "bandwidth_min"} <= set(data["violated"])
    assert "Traceback" not in err


def test_tune_bad_file_and_unwritable_plot_dir(tmp_path):
    rc, _, err = _run(["tune", str(tmp_path / "missing.toml")])
    assert rc == 2 and err.count("\n") == 1 and err.startswith("seaopt: error:")
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, _, err = _run(["tune", str(PAPER), "--plot", str(blocker / "sub")])
    assert rc == 2 and err.count("\n") == 1 and "cannot write" in err


def test_mu_bad_input_is_one_line(tmp_path):
    rc, _, err = _run(["mu", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")])
    assert rc == 2 and err.count("\n") == 1 and err.startswith("seaopt: error:")
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, _, err = _run(["mu", str(PAPER), "--out", str(blocker / "sub")])
    assert rc == 2 and err.count("\n") == 1 and "cannot write" in err


def test_mu_writes_summary_json_and_figures(tmp_path):
    """``seaopt mu --synthesize``: four designs, the mu NLP and D-K; every figure referenced, strict JSON."""
    rc, _, err = _run(["mu", str(PAPER), "--synthesize", "--out", str(tmp_path)])
    assert rc == 0, err
    text = (tmp_path / "mu.md").read_text()
    data = json.loads((tmp_path / "mu.json").read_text())
    assert [d["name"] for d in data["mu"]["designs"]][:4] == ["previous", "seaopt", "robust", "PD only"]
    for d in data["mu"]["designs"]:  # the upper bound is never below the lower bound
        assert d["mu_rp_upper_peak"] >= d["mu_rp_lower_peak"] * (1 - 1e-9)
    iterations = data["dk"]["dk"]["iterations"]
    assert len(iterations) >= 2 and iterations[-1]["mu_peak"] < iterations[0]["mu_peak"]
    assert "## D-K iteration" in text and "## Exact scenario check" in text
    analysis = data["dk"]["analysis"]  # the mu controller in the PD + DOB designs' mu view
    assert analysis["mu_rp_upper_peak"] >= analysis["mu_rp_lower_peak"] * (1 - 1e-9)
    assert "| mu controller |" in text
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["control_signal.png", "controller_bode.png", "cover.png", "mu.png", "mu_iterations.png"]
    assert all(f"({p})" in text for p in pngs)
    assert "wrote" in err
    # stage lines with elapsed times, the D-K iterations among them
    assert "D-K mu-synthesis" in err and "] mu figures ..." in err
    assert re.search(r"D-K iteration \d+(/\d+)?: gamma", err)  # a line per iteration, numbered either way


def _small_box_file(tmp_path: Path, samples: int = 40) -> Path:
    text = PAPER.read_text().replace('name = "paper"', 'name = "paper_box"')
    text += f'\n[uncertainty]\nrelative = {{ k_b = 0.2, I_m = 0.2 }}\nsamples = {samples}\nseed = 3\n'
    path = tmp_path / "box.toml"
    path.write_text(text)
    return path


def test_tune_with_a_box_runs_the_worst_case_loop(tmp_path):
    """`[uncertainty]` with a box: rounds, the worst point per goal, Monte-Carlo; JSON and figure."""
    path = _small_box_file(tmp_path)
    rc, out, err = _run(["tune", str(path), "--json", "--plot", str(tmp_path / "figs")])
    assert rc == 0, err
    robust = json.loads(out)["robust"]
    assert robust["status"] == "robust"
    assert robust["rounds"][0]["plants"] == 5  # nominal and the four corners
    goals = {g["goal"] for g in robust["worst_case"]["goals"]}
    assert {"phase_margin_deg", "delay_margin_s", "stable"} <= goals
    assert all(g["normalised"] <= 1.0 for g in robust["worst_case"]["goals"])
    assert robust["monte_carlo"]["samples"] == 40 and robust["monte_carlo"]["met"] == 40
    assert (tmp_path / "figs" / "monte_carlo.png").stat().st_size > 10_000


def test_tune_text_lists_each_plant_and_the_worst_case(tmp_path):
    path = PAPER.parent / "paper_threebody.toml"
    rc, out, _ = _run(["tune", str(path)])
    assert rc == 0
    assert "per plant, worst over the loads:" in out and "three-body (I_g = 0.07885)" in out
    # every requirement names the plant and load of its worst value
    assert "worst at" in out and re.search(r"three-body \(I_g = 0.07885\), I_l = [0-9.]+", out)
    rc, out, _ = _run(["tune", str(_small_box_file(tmp_path, 10))])
    assert rc == 0
    assert "robust tune over the box: ROBUST" in out and "worst point of the box per hard goal" in out


def test_a_reader_that_leaves_early_gets_no_traceback():
    """`seaopt tune ... | head -1`: the pipe closes before the tables are written."""
    proc = subprocess.Popen([sys.executable, "-c", "from seaopt.cli import main; raise SystemExit(main())",
                             "tune", str(PAPER), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before anything is printed
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 1
    assert "Traceback" not in err and "BrokenPipeError" not in err, err


def test_plot_draws_each_goal_on_each_plant(tmp_path):
    problem = PAPER.parent / "paper_threebody.toml"
    rc, _, err = _run(["tune", str(problem), "--plot", str(tmp_path), "--quiet"])
    assert rc == 0, err
    names = {p.name for p in tmp_path.glob("goal_*.png")}
    assert {"goal_phase_margin_deg.png", "goal_phase_margin_deg_plant1.png"} <= names
    assert "goal_effort_max_db_plant1.png" not in names  # the nominal effort is the same on every plant
