"""seaopt.loop.statespace.modal_response: the eigenvector route of a frequency response.

It must equal the LU solves where ``A`` is diagonalisable and well conditioned, keep their shapes,
and fall back to them where the eigenvectors are near-singular (a defective ``A``).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from seaopt.loop import systems
from seaopt.loop.controller import BUTTERWORTH2, Design
from seaopt.loop.model import TABLE1, Load, lumped_actuator
from seaopt.loop.responses import LoopSpec
from seaopt.loop.statespace import MODAL_COND_MAX, modal_response, state_space_response

OMEGA = np.logspace(-1, 5, 200)  # rad/s
SPEC = LoopSpec(lumped_actuator(TABLE1), lumped_actuator(TABLE1), BUTTERWORTH2)
DESIGN = Design(Kp=4.6, Kd=0.0238, wc=452.0)


def _random_stable(seed: int, n: int = 6) -> ct.StateSpace:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) - 4.0 * np.eye(n)
    return ct.ss(A, rng.normal(size=(n, 2)), rng.normal(size=(3, n)), rng.normal(size=(3, 2)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_modal_equals_the_solves_on_every_channel(seed):
    sys = _random_stable(seed)
    s = 1j * OMEGA
    # a random 6-state system has cond(V) ~ 10: the modal sum is good to ~1e-13 here
    assert_allclose(modal_response(sys, s), state_space_response(sys, s), rtol=1e-10, atol=1e-12)
    assert modal_response(sys, s, (2, 1)).shape == (OMEGA.size,)
    one = state_space_response(sys, s)[:, 2, 1]
    assert_allclose(modal_response(sys, s, (2, 1)), one, rtol=1e-10, atol=1e-12)


def test_a_defective_matrix_falls_back_to_the_solves():
    # a Jordan block: eig returns two nearly parallel eigenvectors, cond(V) ~ 1e15 >> MODAL_COND_MAX
    sys = ct.ss([[-1.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    assert np.linalg.cond(np.linalg.eig(sys.A)[1]) > MODAL_COND_MAX
    s = 1j * OMEGA
    assert_array_equal(modal_response(sys, s, (0, 0)), state_space_response(sys, s, (0, 0)))
    assert_allclose(modal_response(sys, s, (0, 0)), 1.0 / (s + 1.0) ** 2, rtol=1e-12)


@pytest.mark.parametrize("name", systems.MAPS)
@pytest.mark.parametrize("load", [None, Load(I_l=0.04)], ids=["nominal", "I_l=0.04"])
def test_modal_maps_locate_what_the_solves_report(name, load):
    """Every map's modal function is the accurate one to 1e-7 above 0.1 rad/s: close enough to locate."""
    exact = systems.map_response_function(SPEC, name, DESIGN, load)(OMEGA)
    fast = systems.map_response_function(SPEC, name, DESIGN, load, modal=True)(OMEGA)
    assert_allclose(fast, exact, rtol=1e-7)
