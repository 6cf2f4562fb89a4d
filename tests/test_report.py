"""seaopt report: files, figures referenced, tables equal to the evaluator, clean failures."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from seaopt.cli import main
from seaopt.loop.metrics import scenario_metrics
from seaopt.problem import load_problem
from seaopt.report.build import COMPARISON_LOADS, SECTIONS, compute_report, printed_vs_computed, write_report
from seaopt.report.data import Section, TimeDomainOptions

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "problems" / "paper.toml"
#: reduced sizes: 20 s chirps (80,000 samples) instead of 200 s, no "hold only" tuning
FAST = TimeDomainOptions(chirp_duration=20.0, step_duration=1.0, window=(1.0, 1.5), offset_duration=50.0,
                         hold_only=False)


@pytest.fixture(scope="module")
def computed():
    """The report's data and the progress lines computing it sent."""
    lines: list[str] = []
    return compute_report(load_problem(PAPER), lines.append, time_domain=FAST), lines


@pytest.fixture(scope="module")
def data(computed):
    return computed[0]


@pytest.fixture(scope="module")
def written(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("report")
    messages: list[str] = []
    md = write_report(load_problem(PAPER), out, messages.append, data=data)
    return out, md, messages


def test_files_and_figures(written):
    out, md, messages = written
    text = md.read_text()
    data = json.loads((out / "results.json").read_text())
    pngs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert pngs, "report.md embeds no figure"
    assert sorted(pngs) == sorted(data["figures"])
    for name in pngs:
        path = out / name
        assert path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {p.name for p in out.glob("*.png")} == set(pngs)  # every PNG written is referenced
    assert len(messages) >= 3  # progress was shown while writing


def test_tables_equal_the_evaluator(written):
    out, _, _ = written
    data = json.loads((out / "results.json").read_text())
    problem = load_problem(PAPER)
    design = data["tuned"]["design"]
    from seaopt.loop.controller import Design

    d = Design(**design)
    for row, load in zip(data["metrics"]["seaopt"], COMPARISON_LOADS, strict=True):
        m = scenario_metrics(problem.spec(), d, load, problem.objective.weight)
        assert row["I_l"] == load.I_l
        assert row["bandwidth"] == pytest.approx(m.bandwidth, rel=1e-12)
        assert row["phase_margin_deg"] == pytest.approx(m.phase_margin_deg, rel=1e-12)
        assert row["delay_margin_s"] == pytest.approx(m.delay_margin_s, rel=1e-12)


def test_printed_vs_computed_rows(data):
    rows = {r[0]: r for r in printed_vs_computed(data)}
    kd = rows["K_d at K_p = 3 (damping rule) [s]"]
    assert kd[1] == 0.019 and kd[2] == pytest.approx(0.0197, rel=1e-3)
    wc = rows["previous design w_c (H-inf DOB) [rad/s]"]
    assert wc[2] == pytest.approx(105.40, rel=1e-3)
    assert data.tuned.status == "optimal" and data.tuned_robust.status == "optimal"
    # the report's optimum keeps stability on the three-body plant or not: the table must say which
    assert set(data.three_body) == {c.label for c in data.controllers}


def test_report_fails_cleanly(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nk_b = -1\n")
    assert main(["report", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seaopt: error:")
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["report", str(PAPER), "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write" in err


def test_time_domain_section(written, data):
    out, md, _ = written
    text = md.read_text()
    results = json.loads((out / "results.json").read_text())
    td = results["time_domain"]
    assert {"chirp_window.png", "frf_simulated.png"} <= set(results["figures"])
    assert set(td["steps"]) == {"seaopt", "previous", "PD only", "ideal"}
    for heading in ("## Time domain", "Where the simulated FRF's offset comes from",
                    "Delay-aware against delay-free tuning"):
        assert heading in text
    # the numbers in the text are the study's own
    study = data.time_domain.study
    free = study.outcome("delay-free")
    dm = free.check("delay_margin_s").value
    assert f"| delay_margin_s (sampled loop) | >= 1.25 ms | {1e3 * dm:.4g} **violated**" in text
    labels = [o["label"] for o in td["delay_study"]["outcomes"]]
    assert labels == ["delay-free", "expected delay", "calibrated"]
    assert td["delay_study"]["outcomes"][-1]["violated"] == []
    # the FRF offset: the exact discrete loop is far closer than the continuous H_ry at 80-190 Hz
    band = td["frf_offset"]["80-190 Hz"]
    assert band["exact discrete closed loop"]["max_mag_db"] < 0.1
    assert band["continuous H_ry"]["max_mag_db"] > 1.0
    assert data.time_domain.windows["seaopt"].t.size == round(0.5 / 2.5e-4) + 1  # the window, not the run


def test_time_domain_progress_names_each_run(computed):
    """The chirp experiment's own lines (one per run) and one line per step experiment, in order."""
    _, lines = computed
    td = [line.removeprefix("time domain: ") for line in lines if line.startswith("time domain: ")]
    names = ["seaopt", "previous", "PD only", "ideal"]
    chirps = [line for line in td if line.startswith("chirp ")]
    assert [c.split(" (")[0] for c in chirps] == [f"chirp {i}/4: {n}" for i, n in enumerate(names, 1)]
    assert all(c.endswith(" samples) ...") for c in chirps)
    steps = [line for line in td if line.startswith("reference and disturbance steps")]
    assert steps == [f"reference and disturbance steps {i}/4: {n} ..." for i, n in enumerate(names, 1)]
    assert td.index(chirps[-1]) < td.index("H1 estimates of 4 chirps ...") < td.index(steps[0])


def test_sections_are_pluggable(tmp_path, data):
    def extra(d, out, progress):
        progress("extra section ...")
        return Section("## Extra\n\nappended by a test", results={"extra": {"problem": d.problem.name}})

    messages: list[str] = []
    md = write_report(load_problem(PAPER), tmp_path, messages.append, data=data, sections=(extra,))
    text = md.read_text()
    assert text.rstrip().endswith("appended by a test") and "## Figures" not in text
    assert [b.__name__ for b in SECTIONS] == ["frequency_section", "time_domain_section", "mu_section",
                                             "model_error_section"]
    assert json.loads((tmp_path / "results.json").read_text())["extra"] == {"problem": "paper"}
    assert "extra section ..." in messages


def test_mu_section(written):
    """The mu section: the study of the report's designs, its figures, every design checked exactly."""
    out, md, _ = written
    text = md.read_text()
    assert "# Structured singular value (mu)" in text
    for name in ("mu_mu.png", "mu_cover.png"):
        assert f"({name})" in text
    mu = json.loads((out / "results.json").read_text())["mu"]
    names = [d["name"] for d in mu["designs"]]
    assert names[:4] == ["previous", "seaopt", "robust", "PD only"]
    for d in mu["mu_nlp"]:  # a mu-NLP design is called robust only if the scenario check agrees
        assert not d["robust"] or d["mu_peak"] < 1.0


def test_passivity_of_every_controller(written, data):
    """Every controller has a row; the PD-only loop is passive, the DOB designs active below a crossing."""
    from seaopt.loop.passivity import passivity
    from seaopt.report.build import passivity_table

    _, md, _ = written
    assert "## Passivity of the interaction port" in md.read_text()
    rows = [line for line in passivity_table(data).splitlines()[2:]]
    assert len(rows) == len(data.controllers)
    for c, row in zip(data.controllers, rows, strict=True):
        p = passivity(c.spec, c.design, data.problem.objective.design_load)
        assert row.startswith(f"| {c.label} |") and ("| yes |" in row) == p.passive
        assert p.passive == (not c.spec.filt.active)  # the report's controllers: PD passive, DOBs not


def test_model_error_section(written):
    """Lumped optimum vs the three-body- and box-robust optima vs the previous H-infinity design."""
    out, md, _ = written
    text = md.read_text()
    assert "# Model error: the three-body plant and a parameter box" in text
    for name in ("monte_carlo_seaopt.png", "monte_carlo_seaopt_box_robust.png"):
        assert f"({name})" in text and (out / name).is_file()
    me = json.loads((out / "results.json").read_text())["model_error"]
    rows = {r["label"]: r for r in me["rows"]}
    assert list(rows) == ["previous H-inf", "seaopt", "seaopt robust (loads)", "seaopt three-body",
                          "seaopt box-robust"]
    # the lumped optimum loses its margins on the three-body plant; the design tuned with it keeps them
    assert not rows["seaopt"]["three_body_ok"] and rows["seaopt three-body"]["three_body_ok"]
    assert rows["seaopt"]["three_body_pm_deg"] < 45.0 <= rows["seaopt three-body"]["three_body_pm_deg"]
    assert me["robust_status"] == "robust"
    assert rows["seaopt box-robust"]["monte_carlo_fraction"] == 1.0
    assert all(v <= 1.0 for v in rows["seaopt box-robust"]["box_worst"].values())
    # robustness costs objective
    assert rows["seaopt three-body"]["objective"] > rows["seaopt"]["objective"]
