"""seaopt.goals.batch: the gridded guess's batch evaluation equals the design-by-design exact route."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPECS

from seaopt import Design, Load
from seaopt.goals.batch import GuessBatch, batch_dc_value
from seaopt.loop.batch_responses import batch_response
from seaopt.loop.maps import MAPS
from seaopt.loop.responses import dc_value

#: exact zeros of the tunables change the order of the DC limit (K_p = 0 is on the guess grid)
KP = np.array([0.0, 0.0, 1.5, 3.0, 20.0, 7.0])
KD = np.array([0.0, 0.01, 0.0, 0.019, 0.05, 0.0])
WC = np.array([1.5, 1e-3, 100.0, 105.4, 2.0, 300.0])


@pytest.mark.parametrize("name", sorted(SPECS))
@pytest.mark.parametrize("load", [None, Load(I_l=0.04), Load(I_l=0.5, d_l=0.3)],
                         ids=["nominal", "free", "viscous"])
@pytest.mark.parametrize("map_name", MAPS)
def test_batch_dc_value_is_dc_value_design_by_design(name, load, map_name):
    spec = SPECS[name]
    try:
        want = np.array([dc_value(spec, map_name, Design(Kp=a, Kd=b, wc=c), load)
                         for a, b, c in zip(KP, KD, WC, strict=True)])
    except ArithmeticError:  # a design whose limit needs a higher order (PD only, K_p = K_d = 0)
        with pytest.raises(ArithmeticError):
            batch_dc_value(spec, map_name, KP, KD, WC, load)
        return
    # the same arithmetic on the same numbers: equal to the last bit, infinities and zeros included
    np.testing.assert_array_equal(batch_dc_value(spec, map_name, KP, KD, WC, load), want)


def test_shared_factors_give_the_maps_of_separate_evaluations():
    spec, load, omega = SPECS["d_gl>0"], Load(I_l=0.04), np.geomspace(0.1, 1e5, 50)
    batch = GuessBatch(spec, KP, KD, WC, omega)
    for name in MAPS:
        want = batch_response(spec, name, KP, KD, WC, omega, load)
        np.testing.assert_array_equal(batch.response(name, load), want)
    assert [d.Kp for d in batch.designs] == KP.tolist()


@pytest.mark.parametrize("name", sorted(SPECS))
def test_a_grid_batch_gives_the_flat_batch_numbers(name):
    spec, omega = SPECS[name], np.geomspace(0.1, 1e5, 40)
    kp, kd, wc = np.array([0.0, 2.0, 9.0]), np.array([0.01, 0.02, 0.0]), np.array([1.0, 50.0, 400.0, 1500.0])
    flat = (np.repeat(kp, wc.size), np.repeat(kd, wc.size), np.tile(wc, kp.size))
    grid = GuessBatch(spec, *flat, omega, (kp[:, None], kd[:, None], wc[None, :]))
    plain = GuessBatch(spec, *flat, omega)
    for load in (None, Load(I_l=0.04)):
        for m in MAPS:
            np.testing.assert_array_equal(grid.response(m, load), plain.response(m, load))
    assert grid.response("H_ry", None).shape == (kp.size * wc.size, omega.size)
