"""The interaction port's passivity: exact sign changes against a dense grid, the PD reference."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt import Design, Load, load_problem
from seaopt.goals import Requirements
from seaopt.loop.controller import QFilter
from seaopt.loop.passivity import passivity, port_impedance
from seaopt.loop.poly import Rational
from seaopt.loop.responses import frequency_response
from seaopt.references import PREVIOUS_DESIGN, REPORT_DESIGN

SPEC = load_problem("problems/paper.toml").spec()
DENSE = np.geomspace(1e-3, 1e7, 400001)
DESIGNS = [PREVIOUS_DESIGN, REPORT_DESIGN, Design(Kp=4.6234, Kd=0.0237694, wc=542.253),
           Design(Kp=4.6, Kd=0.02, wc=10.0), Design(Kp=4.6, Kd=0.02, wc=3.0)]


def _dense_cosine(spec, design: Design, load: Load) -> np.ndarray:
    h = frequency_response(spec, "H_qly", design, DENSE, load)
    z = -h / (1j * DENSE)
    return z.real / np.abs(z)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"wc={d.wc:g}")
@pytest.mark.parametrize("load", [Load(I_l=0.04), Load(I_l=10.0, d_l=0.5)], ids=["free", "damped"])
def test_crossings_and_index_match_a_dense_grid(design, load):
    exact = passivity(SPEC, design, load)
    g = _dense_cosine(SPEC, design, load)
    dense = DENSE[np.flatnonzero(np.diff(np.sign(g)) != 0)]
    assert len(exact.crossings) == dense.size
    # one grid step is 0.006 %: a root-found crossing lies within it of the grid's sign change
    assert_allclose(exact.crossings, dense, rtol=1e-4)
    assert_allclose(exact.index, g.min(), atol=1e-8)
    assert exact.index <= g.min() + 1e-12  # refined, never above a grid value
    assert exact.passive == (g.min() >= 0.0)


def test_the_pd_loop_is_passive_and_the_dob_makes_the_port_active_below_a_crossing():
    pd = dataclasses.replace(SPEC, filt=QFilter(kind="none", order=0))
    assert passivity(pd, REPORT_DESIGN, Load(I_l=0.04)).passive
    optimum = passivity(SPEC, Design(Kp=4.6234, Kd=0.0237694, wc=542.253), Load(I_l=0.04))
    assert not optimum.passive and len(optimum.crossings) == 1
    assert optimum.worst_omega < optimum.crossings[0]  # active below the crossing, passive above
    above = passivity(SPEC, Design(Kp=4.6234, Kd=0.0237694, wc=542.253), Load(I_l=0.04),
                      band=(optimum.crossings[0] * 1.001, math.inf))
    assert above.passive and above.crossings == ()


def test_port_impedance_polynomials_are_the_map():
    design, load = REPORT_DESIGN, Load(I_l=0.04)
    num, den = port_impedance(SPEC, design, load)
    w = np.geomspace(0.1, 1e5, 50)
    z = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    assert_allclose(z, -frequency_response(SPEC, "H_qly", design, w, load) / (1j * w), rtol=1e-8)


def test_rational_arithmetic():
    a, b = Rational([1.0, 2.0], [1.0, 3.0]), Rational([2.0], [1.0, 1.0])
    s = 0.7 + 0.2j
    for got, want in ((a + b, 0), (a - b, 1), (a * b, 2), (a / b, 3), (1.0 - a, 4), (2.0 / a, 5)):
        va = np.polyval([1.0, 2.0], s) / np.polyval([1.0, 3.0], s)
        vb = 2.0 / np.polyval([1.0, 1.0], s)
        expected = [va + vb, va - vb, va * vb, va / vb, 1.0 - va, 2.0 / va][want]
        assert_allclose(np.polyval(got.num, s) / np.polyval(got.den, s), expected, rtol=1e-14)


@pytest.mark.parametrize("table, message", [
    ({"passive": True, "passive_above": 200.0, "passive_below": 100.0}, "passive_above"),
    ({"passive_above": 200.0}, "passive_above"),
    ({"passive": 1.5}, "passive"),
    ({"passive": True, "passive_below": -1.0}, "passive_below"),
])
def test_bad_passivity_options_name_the_key(table, message):
    from seaopt.errors import SeaoptError

    with pytest.raises(SeaoptError, match=message):
        Requirements.from_table(table)


def test_passive_true_is_level_zero_and_round_trips():
    req = Requirements.from_table({"passive": True, "passive_above": 150.0})
    goal = req.get("passive")
    assert goal.level == 0.0 and goal.band == (150.0, math.inf)  # type: ignore[attr-defined]
    assert req.replace(phase_margin_deg=50.0).get("passive") == goal
