"""The ``[uncertainty]`` table of a problem file: boxes, plant variants and every refusal."""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import pytest

from seaopt.errors import ProblemFileError, ValidationError
from seaopt.loop.model import TABLE1
from seaopt.loop.variants import ParameterBox, PlantVariant
from seaopt.problem import TuningProblem, Uncertainty, load_problem, problem_from_dict
from seaopt.problem.tables import allowed_range
from seaopt.problem.uncertainty import MAX_VARIANTS
from seaopt.problem.uncertainty_table import uncertainty_from_table


def _problem(uncertainty: Any = None, **tables: Any) -> dict[str, Any]:
    data: dict[str, Any] = {"plant": dataclasses.asdict(TABLE1), "loads": {"I_l": [0.04]}, **tables}
    if uncertainty is not None:
        data["uncertainty"] = uncertainty
    return data


def _plant(**fields: float):
    return dataclasses.replace(TABLE1, **fields)


# --------------------------------------------------------------------------- good tables

GOOD = [
    ({"relative": {"k_b": 0.2, "I_m": 0.2}},
     Uncertainty(box=ParameterBox.relative(TABLE1, {"k_b": 0.2, "I_m": 0.2}))),
    ({"relative": {"d_mg": 0.0}}, Uncertainty(box=ParameterBox.relative(TABLE1, {"d_mg": 0.0}))),
    ({"absolute": {"d_m": [1.8, 2.6]}}, Uncertainty(box=ParameterBox(TABLE1, {"d_m": (1.8, 2.6)}))),
    ({"absolute": {"k_g": [5000, 20000]}, "relative": {"k_b": 0.1}},
     Uncertainty(box=ParameterBox(TABLE1, {"k_g": (5000.0, 20000.0), "k_b": (0.9 * 5714.0, 1.1 * 5714.0)}))),
    ({"I_g": [0.0, 0.08]}, Uncertainty(box=ParameterBox(TABLE1, {}, (0.0, 0.08)))),
    ({"relative": {"I_m": 0.2}, "I_g": [0.01, 0.2]},
     Uncertainty(box=ParameterBox.relative(TABLE1, {"I_m": 0.2}, (0.01, 0.2)))),
    ({"relative": {"k_b": 0.2}, "samples": 50, "seed": 7, "rounds": 3},
     Uncertainty(box=ParameterBox.relative(TABLE1, {"k_b": 0.2}), samples=50, seed=7, rounds=3)),
    ({"samples": 10, "seed": 1}, Uncertainty(samples=10, seed=1)),  # without a box: allowed, unused
    ({"variant": [{"model": "three_body", "I_g": 0.07885, "k_b": 5000.0, "label": "report's I_g"}]},
     Uncertainty((PlantVariant(_plant(k_b=5000.0), 0.07885, "report's I_g"),))),
    ({"variant": [{"model": "three_body", "I_g": 0.07885}]},
     Uncertainty((PlantVariant(TABLE1, 0.07885, "three-body I_g = 0.07885"),))),
    ({"variant": [{"k_b": 5000}, {"model": "lumped", "d_m": 0.0, "d_gl": 5.0}]},
     Uncertainty((PlantVariant(_plant(k_b=5000.0), 0.0, "k_b = 5000"),
                  PlantVariant(_plant(d_m=0.0, d_gl=5.0), 0.0, "d_m = 0, d_gl = 5")))),
    ({"variant": [{"model": "three_body", "I_g": 0.1, "I_m": 0.4}]},
     Uncertainty((PlantVariant(_plant(I_m=0.4), 0.1, "three-body I_g = 0.1, I_m = 0.4"),))),
    ({"variant": []}, Uncertainty()),
    ({}, Uncertainty()),
]


@pytest.mark.parametrize(("table", "expected"), GOOD, ids=range(len(GOOD)))
def test_good_tables(table, expected):
    got = uncertainty_from_table(table, TABLE1)
    assert got == expected
    assert problem_from_dict(_problem(table)).uncertainty == expected


def test_default_label_and_variant_plant():
    (v,) = uncertainty_from_table({"variant": [{"model": "three_body", "I_g": 0.07885, "k_b": 5000.0}]},
                                  TABLE1).variants
    assert v.label == "three-body I_g = 0.07885, k_b = 5000"
    assert (v.I_g, v.plant.k_b, v.plant.I_m) == (0.07885, 5000.0, TABLE1.I_m)


def test_no_table_is_no_uncertainty():
    assert problem_from_dict(_problem()).uncertainty == Uncertainty()


def test_problem_file_reads_the_table(tmp_path):
    text = "\n".join([
        "[plant]", *(f"{k} = {v!r}" for k, v in dataclasses.asdict(TABLE1).items()),
        "[loads]", "I_l = [0.04, 1.0]",
        "[uncertainty]", "relative = { k_b = 0.2, I_m = 0.2 }", "I_g = [0.0, 0.08]",
        "[[uncertainty.variant]]", 'model = "three_body"', "I_g = 0.07885",
        "[[uncertainty.variant]]", "k_b = 5000.0", 'label = "soft spring"', "",
    ])
    path = tmp_path / "u.toml"
    path.write_text(text, encoding="utf-8")
    prob = load_problem(path)
    assert isinstance(prob, TuningProblem)
    assert prob.uncertainty.box == ParameterBox.relative(TABLE1, {"k_b": 0.2, "I_m": 0.2}, (0.0, 0.08))
    assert [v.label for v in prob.uncertainty.variants] == ["three-body I_g = 0.07885", "soft spring"]


# --------------------------------------------------------------------------- refusals

THREE = {"model": "three_body", "I_g": 0.07885}
BAD = [
    # (table, exception, the field the message names, another phrase it holds)
    ({"box": {}}, ProblemFileError, "uncertainty.box", "allowed keys in uncertainty"),
    ({"relative": {"k_t": 0.2}}, ProblemFileError, "uncertainty.relative.k_t", "k_b"),
    ({"relative": {"d_gl": 0.2}}, ProblemFileError, "uncertainty.relative.d_gl", "allowed keys"),
    ({"absolute": {"n": [1.0, 2.0]}}, ProblemFileError, "uncertainty.absolute.n", "allowed keys"),
    ({"relative": {"k_b": 1.0}}, ValidationError, "uncertainty.relative.k_b", "in [0, 1)"),
    ({"relative": {"k_b": -0.1}}, ValidationError, "uncertainty.relative.k_b", "in [0, 1)"),
    ({"relative": {"k_b": float("nan")}}, ValidationError, "uncertainty.relative.k_b", "in [0, 1)"),
    ({"relative": {"d_m": 0.2}, "absolute": {"d_m": [1.0, 3.0]}}, ProblemFileError,
     "uncertainty.relative.d_m", "not both"),
    ({"absolute": {"d_m": [2.6, 1.8]}}, ValidationError, "uncertainty.absolute.d_m", "0 < lo <= hi"),
    ({"absolute": {"d_m": [0.0, 1.8]}}, ValidationError, "uncertainty.absolute.d_m", "0 < lo <= hi"),
    ({"absolute": {"k_b": [1e5, 1e7]}}, ValidationError, "uncertainty.absolute.k_b", "in [1, 1e6] N m/rad"),
    ({"relative": {"k_b": 0.9}, "absolute": {"k_g": [1e7, 2e8]}}, ValidationError, "uncertainty.absolute.k_g",
     "must keep the box in [1, 1e8] N m/rad"),
    ({"I_g": [0.1, 0.05]}, ValidationError, "uncertainty.I_g", "0 <= lo <= hi < I_m = 0.295"),
    ({"I_g": [0.0, 0.295]}, ValidationError, "uncertainty.I_g", "< I_m = 0.295 kg m^2"),
    ({"relative": {"I_m": 0.5}, "I_g": [0.0, 0.2]}, ValidationError, "uncertainty.I_g", "box's smallest I_m"),
    ({"relative": {}}, ValidationError, "uncertainty.relative", "needs a range"),
    ({"relative": 0.2}, ProblemFileError, "uncertainty.relative", "must be a table"),
    ({"absolute": {"d_m": 2.0}}, ProblemFileError, "uncertainty.absolute.d_m", "[lo, hi]"),
    ({"absolute": {"d_m": [1.0, 2.0, 3.0]}}, ProblemFileError, "uncertainty.absolute.d_m", "[lo, hi]"),
    ({"relative": {"k_b": "0.2"}}, ProblemFileError, "uncertainty.relative.k_b", "must be a number"),
    ({"relative": {"k_b": True}}, ProblemFileError, "uncertainty.relative.k_b", "must be a number"),
    ({"I_g": [0.0, "a"]}, ProblemFileError, "uncertainty.I_g", "must be a number"),
    ({"I_g": 0.05}, ProblemFileError, "uncertainty.I_g", "[lo, hi]"),
    ({"relative": {"k_b": 0.1}, "samples": 0}, ValidationError, "uncertainty.samples", "[1, 100000]"),
    ({"samples": 10**6}, ValidationError, "uncertainty.samples", "[1, 100000]"),
    ({"samples": 1.5}, ProblemFileError, "uncertainty.samples", "an integer in [1, 100000]"),
    ({"seed": -1}, ValidationError, "uncertainty.seed", "[0, 4294967295]"),
    ({"seed": "0"}, ProblemFileError, "uncertainty.seed", "an integer"),
    ({"rounds": 0}, ValidationError, "uncertainty.rounds", "[1, 20]"),
    ({"rounds": True}, ProblemFileError, "uncertainty.rounds", "an integer"),
    ({"variant": [{"model": "three_body"}]}, ProblemFileError, "uncertainty.variant[0].I_g", "is required"),
    ({"variant": [{"I_g": 0.05, "k_b": 5000.0}]}, ProblemFileError, "uncertainty.variant[0].I_g",
     "only for model = 'three_body'"),
    ({"variant": [{"model": "three_body", "I_g": 0.295}]}, ValidationError, "uncertainty.variant[0].I_g",
     "in (0, I_m) = (0, 0.295)"),
    ({"variant": [{"model": "three_body", "I_g": 0.2, "I_m": 0.1}]}, ValidationError,
     "uncertainty.variant[0].I_g", "(0, 0.1)"),
    ({"variant": [{"model": "three_body", "I_g": 0.0}]}, ValidationError, "uncertainty.variant[0].I_g",
     "in (0, I_m)"),
    ({"variant": [{"model": "three_body", "I_g": "big"}]}, ProblemFileError, "uncertainty.variant[0].I_g",
     "must be a number"),
    ({"variant": [{"model": "3body", "I_g": 0.05}]}, ValidationError, "uncertainty.variant[0].model",
     "'lumped' or 'three_body'"),
    ({"variant": [{"model": 3}]}, ProblemFileError, "uncertainty.variant[0].model", "'lumped' or"),
    ({"variant": [{**THREE, "label": "x"}, {"k_b": 5000.0, "label": "x"}]}, ValidationError,
     "uncertainty.variant[1].label", "must differ"),
    ({"variant": [{"k_b": 5000.0}, {"k_b": 5000}]}, ValidationError, "uncertainty.variant[1].label",
     "must differ"),
    ({"variant": [{**THREE, "label": "a"}, {**THREE, "label": "b"}]}, ValidationError,
     "uncertainty.variant[1]", "the plant of variant[0] again"),
    ({"variant": [{"k_b": 5714.0}]}, ValidationError, "uncertainty.variant[0]", "differ from the nominal"),
    ({"variant": [{}]}, ValidationError, "uncertainty.variant[0]", "differ from the nominal"),
    ({"variant": [THREE, {"k_b": 1e7}]}, ValidationError, "uncertainty.variant[1].k_b",
     "in [1, 1e6] N m/rad"),
    ({"variant": [{"d_mg": 1e-5}]}, ValidationError, "uncertainty.variant[0].d_mg", "0 or in [0.01, 1e6]"),
    ({"variant": [{"I_m": -1.0}]}, ValidationError, "uncertainty.variant[0].I_m", "[1e-5, 1e3] kg m^2"),
    ({"variant": [{"k_b": "5000"}]}, ProblemFileError, "uncertainty.variant[0].k_b", "must be a number"),
    ({"variant": [{"n": 100.0}]}, ProblemFileError, "uncertainty.variant[0].n", "allowed keys"),
    ({"variant": [{"k_b": 5000.0, "label": 1}]}, ProblemFileError, "uncertainty.variant[0].label",
     "one-line string"),
    ({"variant": [{"k_b": 5000.0, "label": " "}]}, ValidationError, "uncertainty.variant[0].label",
     "non-empty"),
    ({"variant": [{"k_b": 5000.0, "label": "a\nb"}]}, ValidationError, "uncertainty.variant[0].label",
     "one-line"),
    ({"variant": [{"k_b": 5000.0 + i} for i in range(MAX_VARIANTS + 1)]}, ValidationError,
     "uncertainty.variant", f"at most {MAX_VARIANTS} plants, got {MAX_VARIANTS + 1}"),
    ({"variant": {"k_b": 5000.0}}, ProblemFileError, "uncertainty.variant", "an array of at most 24 tables"),
    ({"variant": [1.0]}, ProblemFileError, "uncertainty.variant[0]", "must be a table"),
    (["relative"], ProblemFileError, "uncertainty", "must be a table"),
]


@pytest.mark.parametrize(("table", "error", "field", "phrase"), BAD, ids=range(len(BAD)))
def test_bad_tables_are_refused_naming_the_field(table, error, field, phrase):
    with pytest.raises(error, match=re.escape(f"`{field}")) as info:
        uncertainty_from_table(table, TABLE1)
    message = str(info.value)
    assert phrase in message and "\n" not in message, message
    with pytest.raises(error, match=re.escape(f"`{field}")):  # the same through problem_from_dict
        problem_from_dict(_problem(table))


def test_relative_box_must_stay_in_the_plant_range():
    phrase = "`uncertainty.relative.k_b` must keep the box in [1, 1e6] N m/rad, got [720000, 1.08e+06]"
    with pytest.raises(ValidationError, match=re.escape(phrase)):
        uncertainty_from_table({"relative": {"k_b": 0.2}}, _plant(k_b=9e5))


def test_relative_range_about_zero_is_refused():
    phrase = "`uncertainty.relative.d_mg`: the plant's d_mg is 0; give `uncertainty.absolute.d_mg`"
    with pytest.raises(ValidationError, match=re.escape(phrase)):
        uncertainty_from_table({"relative": {"d_mg": 0.2}}, _plant(d_mg=0.0))


def test_huge_integers_name_the_range():
    with pytest.raises(ValidationError, match=re.escape("`uncertainty.relative.k_b` must be in [0, 1)")):
        problem_from_dict(_problem({"relative": {"k_b": 10**400}}))
    with pytest.raises(ValidationError, match=re.escape("`uncertainty.variant.k_g` must be in [1, 1e8]")):
        problem_from_dict(_problem({"variant": [{"k_g": 10**400}]}))
    with pytest.raises(ValidationError, match=re.escape("`uncertainty.absolute.d_m` must be [lo, hi]")):
        uncertainty_from_table({"absolute": {"d_m": [1, 10**400]}}, TABLE1)
    assert allowed_range("uncertainty", "samples") == "an integer in [1, 100000]"


def test_budget_counts_every_plant():
    loads = {"I_l_min": 0.04, "I_l_max": 10.0, "count": 4}
    variants = {"variant": [{"k_b": 5000.0}]}
    assert problem_from_dict(_problem(variants, loads=loads, grid={"points": 5000})).grid.points == 5000
    too_many = {"variant": [{"k_b": 5000.0}, {"k_b": 6000.0}]}  # 4 loads x 3 plants x 5000 points
    with pytest.raises(ValidationError, match=re.escape(
            "`loads` x plants x `grid.points` must be at most 40000, got 4 x 3 x 5000")) as info:
        problem_from_dict(_problem(too_many, loads=loads, grid={"points": 5000}))
    assert "use fewer loads, variants or points" in str(info.value)
