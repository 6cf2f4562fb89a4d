"""The SEA's D-K problem: generalised-plant channels against the block diagram, ideal model, weights.

The D-K iteration itself is tested on the textbook example in ``test_dk.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from seaopt.errors import ValidationError
from seaopt.loop.model import TABLE1, loaded_plant, lumped_actuator
from seaopt.loop.systems import state_space_response
from seaopt.robust.dk_plant import SEA_BLOCKS, DKWeights, ideal_model, sea_plant


@pytest.mark.parametrize("uncertainty", ["lft", "cover"])
def test_sea_plant_channels_match_the_block_diagram(uncertainty):
    """Closing the uncertainty with the real load delta_r = 1 (I_l = 0.04) or checking the cover's
    entries: the plant's channels equal the hand-built maps at several frequencies."""
    W = DKWeights(delay_s=0.0)
    P = sea_plant(TABLE1, W, uncertainty=uncertainty)
    assert P.input_labels == ["w_Delta", "r_in", "d_in", "n_in", "u"]
    assert P.output_labels == ["z_Delta", "e", "u_w", "r", "y_m"]
    w = np.logspace(0, 4, 9)
    s = 1j * w
    act = lumped_actuator(TABLE1)
    H = state_space_response(P, s)
    wn = W.wn * (s / W.wn_zero + 1) / (s / W.wn_pole + 1)
    np.testing.assert_allclose(H[:, 4, 3], wn, rtol=1e-9)  # n_in -> y_m
    np.testing.assert_allclose(H[:, 2, 4], W.wu, rtol=1e-12)  # u -> u_w
    np.testing.assert_allclose(H[:, 3, 1], W.ws, rtol=1e-12)  # r_in -> r
    if uncertainty == "lft":
        # the loaded plant at I_l = 0.04 kg m^2 is the upper LFT with delta_r = 1
        M = H
        Hyu = M[:, 4, 4] + M[:, 4, 0] * M[:, 0, 4] / (1.0 - M[:, 0, 0])
        num, den = loaded_plant(act, 0.04)
        np.testing.assert_allclose(Hyu, np.polyval(num, s) / np.polyval(den, s), rtol=1e-7)
    else:
        np.testing.assert_allclose(H[:, 4, 4], np.polyval(act.torque_num, s) / np.polyval(act.den, s),
                                   rtol=1e-9)


def test_ideal_model_is_the_pd_closed_loop():
    """W_f has unit DC gain (lambda + K_p over 1 + K_p with P_n(0) = 1) and relative degree 2."""
    Wf = ideal_model(TABLE1, 3.0, 0.019)
    np.testing.assert_allclose(state_space_response(Wf, np.array([0j]))[0, 0, 0].real, 1.0, rtol=1e-12)
    assert Wf.nstates == 3 and float(Wf.D[0, 0]) == 0.0
    assert SEA_BLOCKS == ((1, 1), (3, 2))


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"wu": 0.0}, "wu"), ({"we_high": 1.0}, "we_high"), ({"pade_order": 0}, "pade_order"),
    ({"delay_s": -1.0}, "delay_s"),
])
def test_weights_validation(kwargs, match):
    with pytest.raises(ValidationError, match=match):
        DKWeights(**kwargs)
