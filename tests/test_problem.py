"""Problem files: the report's problem, the TOML format and its error messages."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ProblemFileError, SeaoptError, ValidationError
from seaopt.goals import Requirements
from seaopt.loop.controller import BUTTERWORTH2, QFilter
from seaopt.loop.model import TABLE1, Load
from seaopt.problem import Bounds, Grid, TuningProblem, load_problem, problem_from_dict

PAPER = Path(__file__).parent.parent / "problems" / "paper.toml"

# report Table 1, as TOML values (formulation.md section 1)
PLANT = {
    "n": "80.0", "k_tau": "0.078", "I_m": "0.295", "d_m": "2.22", "d_mg": "80.0", "d_gl": "0.0",
    "k_g": "1.0e4", "k_b": "5714.0", "d_cm": "3.54",
}


def _write(tmp_path: Path, *, top: str = "", plant: dict[str, str | None] | None = None,
           loads: str = "I_l = [0.04]", rest: str = "") -> Path:
    """A problem file: Table 1 with ``plant`` overrides (None drops a key), then ``rest``."""
    values = dict(PLANT)
    values.update(plant or {})
    plant_lines = "\n".join(f"{k} = {v}" for k, v in values.items() if v is not None)
    plant_table = f"[plant]\n{plant_lines}\n" if plant_lines else ""
    text = f"{top}\n{plant_table}\n[loads]\n{loads}\n\n{rest}\n"
    path = tmp_path / "case.toml"
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- the report's problem


def test_paper_problem_has_report_values():
    prob = load_problem(PAPER)
    assert isinstance(prob, TuningProblem)
    assert prob.name == "paper"
    assert prob.plant == TABLE1  # report Table 1
    assert prob.loads == (Load(I_l=0.04, d_l=0.0),)  # report's worst-case load
    assert prob.filt == BUTTERWORTH2
    assert prob.damping_ratio == 0.875  # report section on the damping rule
    assert prob.damping_fit_degree == 8  # report: 8th-degree fit
    # formulation.md section 5: PM >= 45 deg, DM >= 1.25 ms, w_b >= 40 rad/s, ||H_ru^n|| <= 15 dB
    assert prob.requirements == Requirements(
        phase_margin_deg=45.0, delay_margin_s=1.25e-3, bandwidth_min=40.0, effort_max_db=15.0,
        effort_map="nominal",
    )
    assert prob.requirements.active() == {
        "phase_margin_deg": 45.0, "delay_margin_s": 1.25e-3, "bandwidth_min": 40.0, "effort_max_db": 15.0,
    }
    # report: 0 <= K_p <= 20, 0 <= w_c <= 1500 rad/s
    assert prob.bounds == Bounds(Kp=(0.0, 20.0), Kd=(0.0, 0.2), wc=(0.0, 1500.0))
    assert prob.objective.weight == 0.5  # formulation.md: report does not state w; default 0.5
    assert prob.objective.design_load == Load(I_l=0.04)
    assert prob.grid == Grid(omega_min=1.0, omega_max=1e5, points=200)


def test_paper_problem_accepts_str_path():
    assert load_problem(str(PAPER)).plant == TABLE1


def test_spec_uses_lumped_plant():
    spec = load_problem(PAPER).spec()
    assert spec.nominal.name == "lumped"


def test_minimal_file_gets_defaults(tmp_path):
    prob = load_problem(_write(tmp_path))
    assert prob.name == "case"  # file stem
    assert prob.filt == QFilter() and prob.requirements == Requirements() and prob.bounds == Bounds()
    assert prob.objective.design_load == Load(I_l=0.04)


def test_problem_from_dict_of_table1():
    prob = problem_from_dict({"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": 0.04}})
    assert prob.plant == TABLE1 and prob.loads == (Load(I_l=0.04),) and prob.name == "problem"


def test_integers_are_accepted_as_numbers(tmp_path):
    prob = load_problem(_write(tmp_path, plant={"n": "80", "k_g": "10000", "k_b": "5714"}))
    assert prob.plant == TABLE1
    assert isinstance(prob.plant.k_g, float)


# --------------------------------------------------------------------------- loads, switches, defaults


def test_log_spaced_loads(tmp_path):
    # formulation.md section 5, robust variant: 7 loads log-spaced over 0.04 ... 10
    prob = load_problem(_write(tmp_path, loads="I_l_min = 0.04\nI_l_max = 10.0\ncount = 7\nd_l = 0.25"))
    values = np.array([ld.I_l for ld in prob.loads])
    assert len(values) == 7 and values[0] == 0.04 and values[-1] == 10.0
    assert_allclose(values[1:] / values[:-1], 250.0 ** (1 / 6), rtol=1e-12, atol=0.0)
    assert all(ld.d_l == 0.25 for ld in prob.loads)
    assert prob.objective.design_load == Load(I_l=0.04, d_l=0.25)


def test_design_load_defaults_to_smallest(tmp_path):
    prob = load_problem(_write(tmp_path, loads="I_l = [1.0, 0.04, 10.0]\nd_l = 0.1"))
    assert [ld.I_l for ld in prob.loads] == [1.0, 0.04, 10.0]
    assert prob.objective.design_load == Load(I_l=0.04, d_l=0.1)


def test_design_load_can_be_given(tmp_path):
    prob = load_problem(_write(tmp_path, loads="I_l = [0.04, 1.0]", rest="[objective]\ndesign_load = 1.0"))
    assert prob.objective.design_load == Load(I_l=1.0)


def test_scalar_load(tmp_path):
    assert load_problem(_write(tmp_path, loads="I_l = 0.5")).loads == (Load(I_l=0.5),)


def test_requirement_switched_off(tmp_path):
    prob = load_problem(_write(tmp_path, rest="[requirements]\nbandwidth_min = false\neffort_max_db = 12.0"))
    assert "bandwidth_min" not in prob.requirements.active()
    assert prob.requirements.active() == {
        "phase_margin_deg": 45.0, "delay_margin_s": 1.25e-3, "effort_max_db": 12.0,
    }


def test_first_order_filter_allowed_with_sensor_damping(tmp_path):
    prob = load_problem(_write(tmp_path, plant={"d_gl": "5.0"}, rest="[controller]\nfilter_order = 1"))
    assert prob.filt == QFilter(kind="butterworth", order=1)


def test_binomial_filter(tmp_path):
    prob = load_problem(_write(tmp_path, rest='[controller]\nfilter = "binomial"\nfilter_order = 3'))
    assert prob.filt == QFilter(kind="binomial", order=3)


# --------------------------------------------------------------------------- bad input


BAD = [
    # (id, file pieces, exception type, substrings the message must contain)
    ("unknown-top-level-key", {"top": 'colour = "red"'}, ProblemFileError, ["colour"]),
    ("unknown-table", {"rest": "[solver]\nmax_iter = 3"}, ProblemFileError, ["solver"]),
    ("unknown-plant-key", {"plant": {"k_x": "1.0"}}, ProblemFileError, ["plant.k_x"]),
    ("missing-plant-key", {"plant": {"k_b": None}}, ProblemFileError, ["plant.k_b", "required"]),
    ("negative-stiffness", {"plant": {"k_b": "-5714.0"}}, ValidationError,
     ["plant.k_b", "positive", "-5714.0"]),
    ("zero-inertia", {"plant": {"I_m": "0.0"}}, ValidationError, ["plant.I_m", "positive"]),
    ("nan", {"plant": {"k_g": "nan"}}, ValidationError, ["plant.k_g", "finite"]),
    ("inf", {"plant": {"d_m": "inf"}}, ValidationError, ["plant.d_m", "finite"]),
    ("negative-damping", {"plant": {"d_mg": "-80.0"}}, ValidationError, ["plant.d_mg", ">= 0"]),
    ("string-for-number", {"plant": {"k_b": '"5714"'}}, ProblemFileError, ["plant.k_b", "number"]),
    ("bool-for-number", {"plant": {"n": "true"}}, ProblemFileError, ["plant.n", "number"]),
    ("plant-not-a-table", {"top": "plant = 3", "plant": dict.fromkeys(PLANT)}, ProblemFileError,
     ["`plant` must be a table"]),
    ("no-plant-table", {"plant": dict.fromkeys(PLANT)}, ProblemFileError, ["plant.n", "required"]),
    ("bounds-wrong-order", {"rest": "[bounds]\nKp = [20.0, 0.0]"}, ValidationError,
     ["bounds.Kp", "lower < upper"]),
    ("bounds-not-a-pair", {"rest": "[bounds]\nwc = [0.0]"}, ProblemFileError, ["bounds.wc"]),
    ("bounds-negative", {"rest": "[bounds]\nKd = [-0.1, 0.2]"}, ValidationError, ["bounds.Kd"]),
    ("bounds-nan", {"rest": "[bounds]\nwc = [0.0, nan]"}, ValidationError, ["bounds.wc"]),
    ("improper-q", {"rest": "[controller]\nfilter_order = 1"}, ValidationError,
     ["controller.filter_order", ">= 2"]),
    ("bad-filter-kind", {"rest": '[controller]\nfilter = "cheby"'}, ValidationError, ["controller.filter"]),
    ("filter-order-string", {"rest": '[controller]\nfilter_order = "2"'}, ValidationError,
     ["controller.filter_order"]),
    ("unknown-controller-key", {"rest": "[controller]\ngain = 1.0"}, ProblemFileError, ["controller.gain"]),
    ("damping-ratio", {"rest": "[controller]\ndamping_ratio = 1.0"}, ValidationError,
     ["controller.damping_ratio"]),
    ("fit-degree-float", {"rest": "[controller]\ndamping_fit_degree = 8.0"}, ValidationError,
     ["controller.damping_fit_degree"]),
    ("I_l-and-I_l_min", {"loads": "I_l = [0.04]\nI_l_min = 0.04"}, ProblemFileError,
     ["loads", "I_l", "I_l_min"]),
    ("loads-missing-count", {"loads": "I_l_min = 0.04\nI_l_max = 10.0"}, ProblemFileError,
     ["loads", "count"]),
    ("loads-count-float", {"loads": "I_l_min = 0.04\nI_l_max = 10.0\ncount = 7.0"}, ProblemFileError,
     ["loads.count"]),
    ("loads-wrong-order", {"loads": "I_l_min = 10.0\nI_l_max = 0.04\ncount = 7"}, ValidationError,
     ["I_l_max", "I_l_min"]),
    ("load-zero", {"loads": "I_l = [0.04, 0.0]"}, ValidationError, ["loads.I_l", "positive"]),
    ("load-friction-negative", {"loads": "I_l = [0.04]\nd_l = -1.0"}, ValidationError, ["loads.d_l"]),
    ("load-string", {"loads": 'I_l = ["0.04"]'}, ProblemFileError, ["loads.I_l"]),
    ("unknown-load-key", {"loads": "I_l = [0.04]\nmass = 1.0"}, ProblemFileError, ["loads.mass"]),
    ("unknown-requirement", {"rest": "[requirements]\novershoot = 3.0"}, ProblemFileError,
     ["requirements.overshoot"]),
    ("requirement-true", {"rest": "[requirements]\nphase_margin_deg = true"}, ProblemFileError,
     ["requirements.phase_margin_deg"]),
    ("requirement-range", {"rest": "[requirements]\nphase_margin_deg = 200.0"}, ValidationError,
     ["requirements.phase_margin_deg"]),
    ("effort-nan", {"rest": "[requirements]\neffort_max_db = nan"}, ValidationError,
     ["requirements.effort_max_db"]),
    ("effort-map", {"rest": '[requirements]\neffort_map = "peak"'}, ValidationError,
     ["requirements.effort_map"]),
    ("weight", {"rest": "[objective]\nweight = 1.5"}, ValidationError, ["objective.weight"]),
    ("grid-points", {"rest": "[grid]\npoints = 5"}, ValidationError, ["grid.points"]),
    ("grid-order", {"rest": "[grid]\nomega_min = 1e5\nomega_max = 1.0"}, ValidationError,
     ["grid", "omega_min"]),
    ("unknown-grid-key", {"rest": "[grid]\nstep = 1.0"}, ProblemFileError, ["grid.step"]),
]


@pytest.mark.parametrize(("pieces", "exc", "phrases"), [case[1:] for case in BAD], ids=[c[0] for c in BAD])
def test_bad_problem_file(tmp_path, pieces, exc, phrases):
    path = _write(tmp_path, **pieces)
    with pytest.raises(exc) as info:
        load_problem(path)
    assert isinstance(info.value, SeaoptError)
    msg = str(info.value)
    for phrase in phrases:
        assert phrase in msg, f"{phrase!r} not in {msg!r}"


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ProblemFileError, match="not found") as info:
        load_problem(missing)
    assert "nope.toml" in str(info.value)


def test_directory_is_not_a_problem_file(tmp_path):
    with pytest.raises(ProblemFileError, match="not found"):
        load_problem(tmp_path)


def test_invalid_toml(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[plant]\nk_b = = 5714\n", encoding="utf-8")
    with pytest.raises(ProblemFileError, match="not valid TOML") as info:
        load_problem(path)
    assert isinstance(info.value.__cause__, Exception)  # raised "from" the TOML error


def test_binary_file(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00name")
    with pytest.raises(ProblemFileError, match="not a text file"):
        load_problem(path)


# --------------------------------------------------------------------------- messages naming the file's field


def test_empty_load_list_is_a_clean_error(tmp_path):
    # `I_l = []` must be a SeaoptError naming `loads` (TuningProblem has that check), not a bare
    # ValueError from min() of an empty sequence
    with pytest.raises(SeaoptError, match="loads"):
        load_problem(_write(tmp_path, loads="I_l = []"))


def test_bad_design_load_names_its_field(tmp_path):
    # the message must name the key the user wrote, `objective.design_load`, not `loads.I_l`
    with pytest.raises(ValidationError) as info:
        load_problem(_write(tmp_path, rest="[objective]\ndesign_load = -1.0"))
    assert "objective.design_load" in str(info.value)


def test_bad_load_count_names_its_field(tmp_path):
    # the message must name the key the user wrote, `loads.count`, not `loads.num`
    with pytest.raises(ValidationError) as info:
        load_problem(_write(tmp_path, loads="I_l_min = 0.04\nI_l_max = 10.0\ncount = 0"))
    assert "loads.count" in str(info.value)
