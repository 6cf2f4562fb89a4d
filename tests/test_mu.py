"""mu bounds against analytic values (Packard and Doyle 1993, section 9; Zhou, Doyle, Glover ch. 11)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ValidationError
from seaopt.robust.mu import mu_bounds, sigma_max

SCALARS2 = [(1, 1), (1, 1)]


def _random(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


@pytest.mark.parametrize("m", [3 + 4j, -2.5, 1e-8j, 1e6 - 1e6j])
def test_single_complex_scalar_is_magnitude(m: complex) -> None:
    b = mu_bounds(np.array([[m]]), [(1, 1)])
    assert_allclose(b.upper, abs(m), rtol=1e-12)
    assert_allclose(b.lower, abs(m), rtol=1e-12)
    assert_allclose(b.d, 1.0)


@pytest.mark.parametrize("shape", [(3, 3), (2, 4), (4, 2)])
def test_full_complex_block_is_sigma_max(shape: tuple[int, int]) -> None:
    # one block rows x cols: M is cols x rows
    rng = np.random.default_rng(1)
    M = _random(rng, (20, shape[1], shape[0]))
    b = mu_bounds(M, [shape])
    sv = np.linalg.svd(M, compute_uv=False)[:, 0]
    assert_allclose(b.upper, sv, rtol=1e-12)
    assert_allclose(b.lower, sv, rtol=1e-10)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_diagonal_matrix_scalar_blocks_is_max_abs(n: int) -> None:
    rng = np.random.default_rng(n)
    diag = _random(rng, (5, n))
    M = np.zeros((5, n, n), dtype=complex)
    M[:, np.arange(n), np.arange(n)] = diag
    b = mu_bounds(M, [(1, 1)] * n)
    assert_allclose(b.upper, np.max(np.abs(diag), axis=1), rtol=1e-9)
    assert_allclose(b.lower, np.max(np.abs(diag), axis=1), rtol=1e-9)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_rank_one_scalar_blocks_is_sum_abs_products(n: int) -> None:
    # mu(a b^H) = sum |a_i b_i| for scalar blocks, any number of them (rank one: bound exact)
    rng = np.random.default_rng(10 + n)
    a, bv = _random(rng, (6, n)), _random(rng, (6, n))
    M = a[:, :, None] * np.conj(bv)[:, None, :]
    b = mu_bounds(M, [(1, 1)] * n)
    expected = np.sum(np.abs(a * bv), axis=1)
    assert_allclose(b.upper, expected, rtol=1e-6)
    assert_allclose(b.lower, expected, rtol=1e-6)


def test_two_scalar_blocks_triangular_closed_form() -> None:
    # det(I - M Delta) = 1 - a d1 - b c d1 d2 for M = [[a, b], [c, 0]]: mu^2 = |a| mu + |b c|
    rng = np.random.default_rng(3)
    a, bb, c = _random(rng, (3, 50))
    M = np.stack([np.stack([a, bb], -1), np.stack([c, 0 * a], -1)], -2)
    expected = 0.5 * (np.abs(a) + np.sqrt(np.abs(a) ** 2 + 4 * np.abs(bb * c)))
    b = mu_bounds(M, SCALARS2)
    assert_allclose(b.upper, expected, rtol=1e-9)
    assert_allclose(b.lower, expected, rtol=1e-9)


@pytest.mark.parametrize("blocks", [[(1, 1), (1, 1)], [(2, 2), (1, 1)], [(1, 1), (1, 1), (1, 1)],
                                    [(2, 2), (1, 1), (1, 1)]])
def test_upper_equals_mu_for_at_most_three_blocks(blocks: list[tuple[int, int]]) -> None:
    # for <= 3 complex full blocks the D-scaled bound is mu (Doyle 1982); the lower bound reaches it
    rng = np.random.default_rng(len(blocks))
    n = sum(r for r, _ in blocks)
    b = mu_bounds(_random(rng, (40, n, n)), blocks)
    assert_allclose(b.lower, b.upper, rtol=1e-6)


@pytest.mark.parametrize("blocks", [[(1, 1)] * 4, [(1, 1)] * 5, [(2, 2), (1, 1), (1, 1), (1, 1)],
                                    [(1, 2), (2, 1)]])
def test_upper_never_below_lower_and_bounded_by_simple_bounds(blocks: list[tuple[int, int]]) -> None:
    rng = np.random.default_rng(7)
    nz, nw = sum(c for _, c in blocks), sum(r for r, _ in blocks)
    M = _random(rng, (30, nz, nw))
    b = mu_bounds(M, blocks)
    assert np.all(b.upper >= b.lower * (1.0 - 1e-12))
    assert np.all(b.upper <= sigma_max(M) * (1.0 + 1e-9))  # D = I is a feasible scaling
    if nz == nw and all(r == c for r, c in blocks):  # Delta = delta I is in the structure
        assert np.all(b.lower >= np.max(np.abs(np.linalg.eigvals(M)), axis=1) * (1.0 - 1e-9))


def test_scalings_reproduce_upper_bound() -> None:
    rng = np.random.default_rng(5)
    M = _random(rng, (25, 3, 3))
    blocks = [(2, 2), (1, 1)]
    b = mu_bounds(M, blocks)
    assert_allclose(b.d[:, -1], 1.0)
    dz = np.concatenate([np.repeat(b.d[:, :1], 2, 1), b.d[:, 1:]], 1)
    scaled = dz[:, :, None] * M / dz[:, None, :]
    assert_allclose(sigma_max(scaled), b.upper, rtol=1e-12)
    assert b.peak == pytest.approx(float(np.max(b.upper)), rel=1e-15)


def test_transfer_function_matrix_over_frequency() -> None:
    # M(s) = [[a(s), b(s)], [c(s), 0]] from first-order systems: mu follows the closed form at every w
    w = np.geomspace(1e-2, 1e3, 200)
    a, bb, c = (np.asarray(ct.tf(n, d)(1j * w)) for n, d in (([2.0], [1.0, 1.0]), ([1.0, 0.0], [1.0, 10.0]),
                                                              ([5.0], [0.1, 1.0])))
    M = np.stack([np.stack([a, bb], -1), np.stack([c, 0 * a], -1)], -2)
    expected = 0.5 * (np.abs(a) + np.sqrt(np.abs(a) ** 2 + 4 * np.abs(bb * c)))
    assert_allclose(mu_bounds(M, SCALARS2).upper, expected, rtol=1e-9)


def test_sigma_max_closed_form_matches_svd() -> None:
    rng = np.random.default_rng(9)
    A = _random(rng, (500, 2, 2))
    A[0] = np.eye(2)  # repeated singular value: the closed form has no cancellation there
    assert_allclose(sigma_max(A), np.linalg.svd(A, compute_uv=False)[:, 0], rtol=1e-13)


@pytest.mark.parametrize(("M", "blocks"), [
    (np.zeros((2, 2)), [(1, 1)]),
    (np.zeros((2, 3)), [(1, 1), (1, 1)]),
    (np.zeros((2, 2, 2, 2)), [(1, 1), (1, 1)]),
    (np.full((1, 1), np.nan), [(1, 1)]),
    (np.zeros((1, 1)), []),
    (np.zeros((1, 1)), [(0, 1)]),
])
def test_rejects_bad_input(M: np.ndarray, blocks: list[tuple[int, int]]) -> None:
    with pytest.raises(ValidationError):
        mu_bounds(M, blocks)
