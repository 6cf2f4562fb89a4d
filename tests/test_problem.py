"""Problem files: the report's problem, the TOML format and its error messages."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import seaopt
from seaopt.cli import main
from seaopt.errors import ProblemFileError, SeaoptError, ValidationError
from seaopt.goals import Requirements
from seaopt.loop.controller import BUTTERWORTH2, DESIGN_RANGES, QFilter
from seaopt.loop.model import LOAD_RANGES, PLANT_RANGES, TABLE1, Load, log_spaced_loads
from seaopt.problem import (
    MAX_FILE_BYTES,
    MAX_GRID_POINTS,
    MAX_LOAD_POINTS,
    MAX_LOADS,
    REFINEMENT,
    Bounds,
    Grid,
    TuningProblem,
    load_problem,
    nlp_build_estimate,
    problem_from_dict,
)

PAPER = Path(__file__).parent.parent / "problems" / "paper.toml"
PROBLEMS = sorted((Path(__file__).parent.parent / "problems").rglob("*.toml"))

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
    with pytest.raises(ProblemFileError, match="is a directory"):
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


# --------------------------------------------------------------------------- every bundled file stays valid


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_bundled_problem_files_are_valid(path):
    assert load_problem(path).loads


# --------------------------------------------------------------------------- 1. finite but out of range


def _table1_dict(plant=None, loads=None, **tables):
    """A problem dict: Table 1 with ``plant`` overrides, one load of 0.04 kg m^2 unless ``loads``."""
    return {"plant": {**dataclasses.asdict(TABLE1), **(plant or {})}, "loads": loads or {"I_l": [0.04]},
            **tables}


def _one_line_error(exc, data):
    with pytest.raises(exc) as info:
        problem_from_dict(data)
    msg = str(info.value)
    assert "\n" not in msg and isinstance(info.value, SeaoptError)
    return msg


@pytest.mark.parametrize(("plant", "message"), [
    ({"k_g": 1e300}, "`plant.k_g` must be in [1, 1e8] N m/rad, got 1e+300"),
    ({"k_g": 1e30}, "`plant.k_g` must be in [1, 1e8] N m/rad, got 1e+30"),  # python-control disagreed 8 times
    ({"I_m": 1e-9}, "`plant.I_m` must be in [1e-5, 1e3] kg m^2, got 1e-09"),
    ({"k_b": 1e7}, "`plant.k_b` must be in [1, 1e6] N m/rad, got 10000000.0"),
    ({"d_gl": 1e-6}, "`plant.d_gl` must be 0 or in [0.01, 1e4] N m s/rad, got 1e-06"),
    ({"n": 1e9}, "`plant.n` must be in [0.01, 1e6], got 1000000000.0"),
])
def test_out_of_range_plant_names_field_and_range(plant, message):
    assert _one_line_error(ValidationError, _table1_dict(plant)) == message


PLANT_BEYOND = [(n, v) for n, r in PLANT_RANGES.items() for v in (r.hi * 10.0, 1e300)]


@pytest.mark.parametrize(("name", "value"), PLANT_BEYOND, ids=[f"{n}={v:g}" for n, v in PLANT_BEYOND])
def test_every_plant_field_is_range_checked_in_files(tmp_path, name, value):
    with pytest.raises(ValidationError) as info:
        load_problem(_write(tmp_path, plant={name: repr(value)}))
    msg = str(info.value)
    assert "\n" not in msg and "case.toml, line " in msg
    assert f"`plant.{name}` must be {PLANT_RANGES[name]}, got {value!r}" in msg


@pytest.mark.parametrize(("loads", "phrase"), [
    ({"I_l": [1e300]}, "`loads.I_l` must be in [1e-5, 1e5] kg m^2, got 1e+300"),
    ({"I_l": [0.04, 1e-7]}, "`loads.I_l` must be in [1e-5, 1e5] kg m^2, got 1e-07"),
    ({"I_l_min": 1e-9, "I_l_max": 1.0, "count": 3}, "`loads.I_l_min` must be in [1e-5, 1e5] kg m^2"),
    ({"I_l": [0.04], "d_l": 1e9}, "`loads.d_l` must be in [0, 1e4] N m s/rad, got 1000000000.0"),
    # a friction time constant (I_l + I_m) / d_l of 3350 s: the load mode sits below the metrics' range
    ({"I_l": [0.04], "d_l": 1e-4}, "`loads.d_l` must be 0 or at least (I_l + I_m) / 1e3 s = 0.000335"),
    ({"I_l": [0.04, 10.0], "d_l": 0.005}, "at least (I_l + I_m) / 1e3 s = 0.0103 N m s/rad at I_l = 10"),
])
def test_out_of_range_loads(loads, phrase):
    assert phrase in _one_line_error(ValidationError, _table1_dict(loads=loads))


@pytest.mark.parametrize(("tables", "phrase"), [
    ({"controller": {"loop_delay_s": 1e300}}, "`controller.loop_delay_s` must be in [0, 0.1] s, got 1e+300"),
    ({"objective": {"design_load": 1e300}}, "`objective.design_load` must be in [1e-5, 1e5] kg m^2"),
    ({"plant": {**dataclasses.asdict(TABLE1), "k_g": 10**400}},
     "`plant.k_g` must be in [1, 1e8] N m/rad, got an integer of 401 digits"),
    ({"requirements": {"bandwidth_min": -(10**400)}},
     "`requirements.bandwidth_min` must be in [0, 1e6] rad/s, got a negative integer of 401 digits"),
    ({"loads": {"I_l_min": 0.04, "I_l_max": 10.0, "count": 10**400}},
     "`loads.count` must be an integer in [1, 200], got an integer of 401 digits"),
])
def test_other_out_of_range_values(tables, phrase):
    assert phrase in _one_line_error(ValidationError, {**_table1_dict(), **tables})


def _agreement(data, design):
    """The cross-check's disagreements, except effort peaks within 2e-4 dB (docs/ranges.md, I_m)."""
    ev = seaopt.evaluate(problem_from_dict(data), design)
    return [(c.metric, c.seaopt, c.control) for c in ev.check.disagreements
            if not (c.metric == "effort_max_db" and abs(c.seaopt - c.control) < 2e-4)]


ALL_GOALS = {"gain_margin_db": 6.0, "dc_gain_min": 0.5, "peak_ry_max_db": 6.0, "peak_dy_max_db": 6.0,
             "peak_ny_max_db": 6.0}
ENDS = ([("plant", n, v) for n, r in PLANT_RANGES.items() if n not in ("n", "k_tau", "d_cm")
         for v in (r.lo, r.hi)]
        + [("loads", n, v) for n, r in LOAD_RANGES.items() for v in (r.lo, r.hi) if v > 0.0])


@pytest.mark.parametrize(("table", "name", "value"), ENDS, ids=[f"{n}={v:g}" for _, n, v in ENDS])
def test_range_ends_agree_with_python_control(table, name, value):
    # the measurement behind the ranges (docs/ranges.md), one parameter at a time at each end,
    # the previous H-infinity design, every goal's metric compared
    load = {"I_l": 0.04, "d_l": 0.0, **({name: value} if table == "loads" else {})}
    data = _table1_dict({name: value} if table == "plant" else None,
                        {"I_l": [load["I_l"]], "d_l": load["d_l"]}, requirements=ALL_GOALS)
    assert _agreement(data, seaopt.Design(Kp=3.0, Kd=0.019, wc=105.4)) == []


DESIGN_ENDS = [(n, v) for n, r in DESIGN_RANGES.items() for v in (r.lo, r.hi) if v > 0.0]


@pytest.mark.parametrize(("name", "value"), DESIGN_ENDS, ids=[f"{n}={v:g}" for n, v in DESIGN_ENDS])
def test_design_range_ends_agree_with_python_control(name, value):
    design = seaopt.Design(**{"Kp": 3.0, "Kd": 0.019, "wc": 105.4, name: value})
    assert _agreement(_table1_dict(requirements=ALL_GOALS), design) == []


# --------------------------------------------------------------------------- 2. sizes over budget


@pytest.mark.parametrize(("tables", "phrases"), [
    ({"grid": {"points": 100_000_000}},
     ["`grid.points` must be an integer in [10, 5000], got 100000000",
      "1 load x 100000000 points would take"]),
    ({"grid": {"points": 1e8}}, ["`grid.points` must be an integer in [10, 5000], got 100000000.0"]),
    ({"loads": {"I_l_min": 0.04, "I_l_max": 10.0, "count": 5000}},
     ["`loads.count` must be an integer in [1, 200], got 5000", "5000 loads x 200 points would take about"]),
    ({"loads": {"I_l": [0.04 + 0.01 * i for i in range(201)]}},
     ["`loads.I_l` must hold at most 200 inertias, got 201", "201 loads x 200 points"]),
    ({"loads": {"I_l_min": 0.04, "I_l_max": 10.0, "count": 100}, "grid": {"points": 1000}},
     ["`loads` x `grid.points` must be at most 40000, got 100 x 1000", "would take about"]),
    ({"grid": {"omega_max": 1e300}}, ["`grid.omega_max` must be in [1e-3, 1e7] rad/s, got 1e+300"]),
    ({"grid": {"omega_min": 1e-6}}, ["`grid.omega_min` must be in [1e-3, 1e7] rad/s, got 1e-06"]),
])
def test_sizes_over_budget_are_refused_up_front(tables, phrases):
    msg = _one_line_error(ValidationError, {**_table1_dict(), **tables})
    for phrase in phrases:
        assert phrase in msg, f"{phrase!r} not in {msg!r}"


def test_budgets_at_their_limits_are_accepted():
    data = _table1_dict(loads={"I_l_min": 0.04, "I_l_max": 10.0, "count": MAX_LOADS})
    assert len(problem_from_dict(data).loads) == MAX_LOADS
    data = _table1_dict(grid={"points": MAX_GRID_POINTS, "omega_min": 1e-3, "omega_max": 1e7})
    assert problem_from_dict(data).grid.points == MAX_GRID_POINTS
    data = _table1_dict(loads={"I_l_min": 0.04, "I_l_max": 10.0, "count": 8}, grid={"points": 5000})
    assert len(problem_from_dict(data).loads) * 5000 == MAX_LOAD_POINTS


def test_library_leaves_room_for_the_tuners_grid_doublings():
    # tune() doubles the grid up to four times; a Grid itself accepts REFINEMENT x the file's budget
    assert Grid(points=REFINEMENT * MAX_GRID_POINTS).points == 80_000
    with pytest.raises(ValidationError, match=r"`grid\.points` must be an integer in \[10, 80000\]"):
        Grid(points=REFINEMENT * MAX_GRID_POINTS + 1)
    base = load_problem(PAPER)
    with pytest.raises(ValidationError, match=r"`loads` must hold at most 200 load scenarios, got 201"):
        dataclasses.replace(base, loads=log_spaced_loads(0.04, 10.0, 201))


def test_build_estimate_grows_with_loads_and_points():
    t1, gb1 = nlp_build_estimate(1, 200)
    t31, gb31 = nlp_build_estimate(31, 200)
    assert 0.0 < t1 < t31 < nlp_build_estimate(31, 400)[0] and 0.0 < gb1 < gb31
    assert 1.9 / 1.35 < t31 < 1.9 * 1.35  # measured 1.9 s for 31 loads x 200 points
    for loads, points in ((MAX_LOADS, 200), (1, MAX_GRID_POINTS), (8, 5000)):  # the file's budgets
        seconds, gigabytes = nlp_build_estimate(loads, points)
        assert seconds < 60.0 and gigabytes < 2.0


# --------------------------------------------------------------------------- 3. errors naming the right thing


@pytest.mark.parametrize(("bounds", "phrase"), [
    ({"wc": [0.0, 1e12]}, "`bounds.wc[1]` must be in [1, 1e6] rad/s, got 1000000000000.0"),
    ({"wc": [0.0, 0.5]}, "`bounds.wc[1]` must be in [1, 1e6] rad/s, got 0.5"),
    ({"wc": [2e6, 3e6]}, "`bounds.wc[0]` must be in [0, 1e6] rad/s, got 2000000.0"),
    ({"Kp": [0.0, 1e4]}, "`bounds.Kp[1]` must be in [0, 1e3], got 10000.0 (the range of design.Kp"),
    ({"Kd": [0.0, 100.0]}, "`bounds.Kd[1]` must be in [0, 10] s, got 100.0"),
])
def test_bounds_are_checked_against_the_design_ranges(bounds, phrase):
    msg = _one_line_error(ValidationError, _table1_dict(bounds=bounds))
    assert phrase in msg and "design.wc`" not in msg


def test_bounds_at_the_design_ranges_are_accepted():
    b = problem_from_dict(_table1_dict(bounds={"Kp": [0.0, 1e3], "Kd": [0.0, 10.0], "wc": [0.0, 1e6]})).bounds
    assert b == Bounds(Kp=(0.0, 1e3), Kd=(0.0, 10.0), wc=(0.0, 1e6))


def test_not_a_regular_file():
    with pytest.raises(ProblemFileError, match=r"^/dev/null: is not a regular file"):
        load_problem("/dev/null")


@pytest.mark.parametrize("text", ["", "  \n\n\t\n", "\ufeff"])
def test_empty_file(tmp_path, text):
    path = tmp_path / "empty.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProblemFileError, match=r"empty\.toml: is empty"):
        load_problem(path)


def test_oversized_file(tmp_path):
    path = tmp_path / "big.toml"
    path.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(ProblemFileError, match=rf"big\.toml: is {MAX_FILE_BYTES + 1} bytes"):
        load_problem(path)


def test_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes())
    assert dataclasses.replace(load_problem(path), name="paper") == load_problem(PAPER)


def test_utf16_file_is_named(tmp_path):
    path = tmp_path / "utf16.toml"
    path.write_bytes(PAPER.read_text(encoding="utf-8").encode("utf-16"))
    with pytest.raises(ProblemFileError, match=r"utf16\.toml, line 1: not a text file: .*UTF-16"):
        load_problem(path)


@pytest.mark.parametrize(("text", "where"), [
    ("[plant]\nk_b = = 5714\n", "line 2, column 7"),
    ("\ufeff[plant]\nk_b = = 5714\n", "line 2, column 7"),  # the BOM shifts nothing
    ('name = "x"\n[plant\n', "line 2, column 7"),
    ('name = "x"\n[plant]\nn = 1\nn = 2\n', "line 4, column 6"),
    ('name = "x"\nnote = """open\n', "line 3"),  # at the end of the document
])
def test_toml_errors_name_file_and_line(tmp_path, text, where):
    path = tmp_path / "broken.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}, {where}: not valid TOML: ") and "\n" not in msg


@pytest.mark.parametrize(("pieces", "where"), [
    ({"plant": {"k_g": "1e300"}}, "line 9: `plant.k_g`"),
    ({"loads": "d_l = 0.0\nI_l = [1e300]"}, "line 15: `loads.I_l`"),
    ({"rest": "[grid]\n\npoints = 100000000"}, "line 18: `grid.points`"),
    ({"rest": "[solver]\nmax_iter = 3"}, "line 16: unknown table or key `solver`"),
    ({"loads": "I_l = []"}, "line 14: `loads.I_l`"),
])
def test_validation_errors_from_a_file_name_file_and_line(tmp_path, pieces, where):
    with pytest.raises(SeaoptError) as info:
        load_problem(_write(tmp_path, **pieces))
    assert str(info.value).startswith(f"{tmp_path / 'case.toml'}, {where}")


def test_goal_errors_name_their_line(tmp_path):
    # raised by a goal's own check (the loaded effort needs friction), located by the field it names
    with pytest.raises(ValidationError) as info:
        load_problem(_write(tmp_path, rest='[requirements]\neffort_map = "loaded"'))
    assert str(info.value).startswith(f"{tmp_path / 'case.toml'}, line 17: `requirements.effort_map")


@pytest.mark.parametrize("name", ["missing.toml", "dir", "empty.toml"])
def test_cli_prints_one_line_and_exits_2(tmp_path, name, capsys):
    (tmp_path / "dir").mkdir()
    (tmp_path / "empty.toml").write_text("", encoding="utf-8")
    assert main(["tune", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seaopt: error:") and err.count("\n") == 1


# --------------------------------------------------------------------------- 4. nonsense that was accepted


@pytest.mark.parametrize(("loads", "design_load", "listed"), [
    ({"I_l": [0.04]}, 0.5, "[0.04] kg m^2"),
    ({"I_l": [0.04, 1.0, 10.0]}, 2.0, "[0.04, 1, 10] kg m^2"),
    ({"I_l_min": 0.04, "I_l_max": 10.0, "count": 20}, 0.05, "[0.04, 0.05348935, "),
])
def test_design_load_must_be_one_of_the_loads(loads, design_load, listed):
    msg = _one_line_error(ValidationError, _table1_dict(loads=loads, objective={"design_load": design_load}))
    assert msg.startswith("`objective.design_load` must be one of the loads [") and listed in msg
    assert msg.endswith(f"got {design_load!r}")
    assert "(20 loads)" in msg if "count" in loads else "loads)" not in msg


def test_design_load_matches_a_printed_log_spaced_load():
    # the middle log-spaced inertias are not exact decimals: the 7 digits the message shows match
    data = _table1_dict(loads={"I_l_min": 0.04, "I_l_max": 10.0, "count": 7},
                        objective={"design_load": 0.1003961})
    prob = problem_from_dict(data)
    assert prob.objective.design_load == prob.loads[1]


@pytest.mark.parametrize(("loads", "phrase"), [
    ({"I_l": [0.04, 1.0, 0.04]}, "`loads.I_l` must hold different inertias, got 0.04 kg m^2 twice"),
    ({"I_l": [1.0, 1.0, 1.0]}, "got 1.0 kg m^2 3 times"),
    ({"I_l_min": 2.0, "I_l_max": 2.0, "count": 2}, "`loads.count` must be 1 when I_l_min = I_l_max"),
])
def test_duplicate_loads_are_refused(loads, phrase):
    assert phrase in _one_line_error(ValidationError, _table1_dict(loads=loads))


def test_duplicate_loads_are_refused_by_the_library():
    base = load_problem(PAPER)
    with pytest.raises(ValidationError, match=r"`loads` must be different from each other"):
        dataclasses.replace(base, loads=(Load(I_l=0.04), Load(I_l=1.0), Load(I_l=0.04)))
    assert problem_from_dict(_table1_dict(loads={"I_l_min": 2.0, "I_l_max": 2.0, "count": 1})).loads == (
        Load(I_l=2.0),)


# --------------------------------------------------------------------------- 5. the API checks its arguments


@pytest.mark.parametrize("path", [123, None, b"paper.toml", 1.5, ["paper.toml"]])
def test_load_problem_needs_a_path(path):
    with pytest.raises(TypeError, match=r"`path` must be a str or os\.PathLike, got "):
        load_problem(path)


@pytest.mark.parametrize("data", ["x", 3, None, [("plant", {})]])
def test_problem_from_dict_needs_a_mapping(data):
    with pytest.raises(TypeError, match=r"`data` must be a dict of the problem file's tables"):
        problem_from_dict(data)


@pytest.mark.parametrize(("data", "exc", "phrase"), [
    ({1: 2}, ProblemFileError, "unknown table or key `1`"),
    ({**_table1_dict(), "name": 3}, ProblemFileError, "`name` must be a string, got 3"),
    ({"plant": {**dataclasses.asdict(TABLE1), 7: 1.0}, "loads": {"I_l": 0.04}}, ProblemFileError,
     "unknown key `plant.7`"),
])
def test_problem_from_dict_contents(data, exc, phrase):
    assert phrase in _one_line_error(exc, data)


def test_problem_from_dict_default_name_must_be_a_string():
    with pytest.raises(TypeError, match=r"`default_name` must be a str, got int"):
        problem_from_dict(_table1_dict(), default_name=3)


def test_problem_from_dict_accepts_numpy_numbers():
    data = _table1_dict({"k_g": np.float64(1e4), "n": np.int64(80)},
                        {"I_l_min": np.float64(0.04), "I_l_max": 10.0, "count": np.int64(3)},
                        grid={"points": np.int64(200)})
    prob = problem_from_dict(data)
    assert prob.plant == TABLE1 and len(prob.loads) == 3 and prob.grid.points == 200


@pytest.mark.parametrize(("field", "value"), [("plant", dataclasses.asdict(TABLE1)), ("loads", [0.04]),
                                              ("grid", {"points": 200}), ("loads", (0.04,))])
def test_tuning_problem_checks_its_field_types(field, value):
    kwargs = {"plant": TABLE1, "loads": (Load(I_l=0.04),), field: value}
    with pytest.raises(TypeError, match=rf"`TuningProblem\.{field}` must "):
        TuningProblem(**kwargs)
