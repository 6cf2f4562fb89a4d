"""Load-range uncertainty: the multiplicative cover and the exact LFT."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ValidationError
from seaopt.loop.model import TABLE1, loaded_plant, lumped_actuator
from seaopt.loop.poly import polyval
from seaopt.robust.uncertainty import (
    DEFAULT_RANGE,
    LoadRange,
    error_envelope,
    fit_multiplicative_weight,
    parametric_lft,
    relative_error,
)

ACT = lumped_actuator(TABLE1)
WEIGHT = fit_multiplicative_weight(ACT)
# independent of the fit grid (1000 points over 1e-2 ... 1e5), wider and denser
DENSE = np.geomspace(1e-4, 1e6, 6000)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"lo": 0.0}, "lo"), ({"lo": -1.0}, "lo"), ({"lo": 10.0, "hi": 10.0}, "hi"),
    ({"lo": 5.0, "hi": 1.0}, "hi"),
    ({"lo": math.nan}, "lo"), ({"hi": math.inf}, "hi"), ({"d_l": -0.1}, "d_l"), ({"lo": "0.1"}, "lo"),
])
def test_load_range_rejects_bad_values(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ValidationError, match=f"uncertainty.{field}"):
        LoadRange(**kwargs)  # type: ignore[arg-type]


def test_free_load_error_is_minus_one_at_dc() -> None:
    # P(0) = 0 for a free load (docs/formulation.md section 1): delta -> -1 for every inertia
    assert_allclose(relative_error(ACT, np.array([0.04, 1.0, 10.0]), np.array([1e-9])), -1.0, atol=1e-7)


def test_weight_covers_every_sampled_load() -> None:
    loads = np.concatenate([DEFAULT_RANGE.inertias(300), [0.04, 10.0]])
    delta = np.abs(relative_error(ACT, loads, DENSE))
    W = np.abs(WEIGHT.response(DENSE))
    assert np.all(W[None, :] >= delta * (1.0 - 1e-12))
    # the reported coverage is the worst ratio over the envelope; 1 only at the DC end
    assert WEIGHT.coverage >= 1.0
    # the safety factor holds on the resonance ridge, up to what the fit grid can resolve
    assert WEIGHT.coverage_ridge >= WEIGHT.safety * (1.0 - 1e-3)
    ridge = error_envelope(ACT, DEFAULT_RANGE, DENSE) >= 1.0
    assert np.min(W[ridge] / np.max(delta[:, ridge], axis=0)) >= WEIGHT.safety * (1.0 - 1e-3)


def test_weight_is_stable_minimum_phase_unit_dc() -> None:
    assert np.all(np.roots(WEIGHT.num).real < 0.0)
    assert np.all(np.roots(WEIGHT.den).real < 0.0)
    assert WEIGHT.num[-1] / WEIGHT.den[-1] == pytest.approx(1.0, rel=1e-15)
    assert len(WEIGHT.den) > len(WEIGHT.num)  # strictly proper, like delta (~ 1/s^2)


def test_weight_rejects_bad_safety() -> None:
    with pytest.raises(ValidationError, match="safety"):
        fit_multiplicative_weight(ACT, safety=0.9)


@pytest.mark.parametrize("d_l", [0.0, 0.5])
def test_lft_reproduces_loaded_plant_exactly(d_l: float) -> None:
    rng = LoadRange(lo=0.04, hi=10.0, d_l=d_l)
    lft = parametric_lft(ACT, rng)
    loads = np.concatenate([[0.04, 10.0], rng.inertias(9), [0.3]])
    w = np.geomspace(1e-2, 1e5, 300)
    P = lft.plant(w, lft.delta_of(loads))
    pairs = [loaded_plant(ACT, i, d_l) for i in loads]
    exact = np.array([polyval(n, 1j * w) / polyval(d, 1j * w) for n, d in pairs])
    assert_allclose(P, exact, rtol=1e-9)
    assert_allclose(lft.delta_of(np.array([0.04, 10.0])), [1.0, -1.0], atol=1e-14)
    assert_allclose(lft.inertia_of(lft.delta_of(loads)), loads, rtol=1e-13)
