"""Structured singular value (mu) bounds for complex full-block uncertainty.

Convention (used by every caller, the D-K synthesis included): the
uncertainty ``Delta = diag(Delta_1, ..., Delta_F)`` is block diagonal with
complex full blocks, block ``i`` of size ``rows_i x cols_i``; it closes the
loop ``w = Delta z`` around ``z = M w``. Hence ``M`` has ``sum(cols)`` rows
(the signals ``z`` the blocks see) and ``sum(rows)`` columns (the signals
``w`` they return), ordered like the blocks. Square blocks are the usual case;
a robust-performance problem puts its fictitious performance block last.

Bounds, per frequency:

- upper: ``min_d sigma_max(D_z M D_w^-1)`` with ``D = diag(d_i I)``, one
  positive scalar per block and the last one fixed to 1. ``log sigma_max`` is
  convex in ``log d`` (Sezginer and Overton, 1990), so the minimum is global.
  Two blocks: an exact one-dimensional search (coarse grid, then golden
  section), vectorised over frequencies. More blocks: Osborne-balanced start,
  then BFGS with the analytic gradient, per frequency. One block: ``sigma_max``.
  For at most three complex full blocks the bound *is* mu (Doyle, 1982).
- lower: ``rho(M Delta)`` for structured ``Delta`` with unit norm, each a
  valid lower bound by the definition ``mu(M) = max rho(M Delta)``: the
  rank-one blocks built from the singular vectors at the optimal scaling
  (equal to the upper bound where that optimum is smooth) and the result of the
  Packard-Doyle power iteration, plus ``Delta = I`` (``rho(M)``) for square blocks.
  The largest is kept.

References: A. Packard and J. Doyle, "The complex structured singular value",
Automatica 29(1), 1993; K. Zhou, J. Doyle, K. Glover, "Robust and Optimal
Control", 1996, ch. 11.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..errors import ValidationError

__all__ = ["MuBound", "mu_bounds", "sigma_max", "block_slices"]

#: Half-width of the coarse log-scaling search for two blocks [natural-log units].
_LOG_D_HALF_WIDTH = 30.0
#: Coarse-grid step before the golden-section refinement [natural-log units].
_LOG_D_STEP = 1.0
#: Golden-section iterations: the bracket shrinks by 0.618 each, to about 1e-13.
_GOLDEN_ITERATIONS = 70
#: Power-iteration steps for the lower bound.
_POWER_ITERATIONS = 60


@dataclass(frozen=True)
class MuBound:
    """Upper and lower bounds of mu over frequency.

    Parameters
    ----------
    upper : numpy.ndarray
        ``(nf,)`` D-scaled upper bound per frequency [-].
    lower : numpy.ndarray
        ``(nf,)`` lower bound per frequency [-], ``<= upper``.
    d : numpy.ndarray
        ``(nf, nblocks)`` optimal positive scalings, the last block's fixed to 1.
    """

    upper: np.ndarray
    lower: np.ndarray
    d: np.ndarray

    @property
    def peak(self) -> float:
        """Largest upper bound over the frequencies [-]."""
        return float(np.max(self.upper))

    @property
    def lower_peak(self) -> float:
        """Largest lower bound over the frequencies [-]."""
        return float(np.max(self.lower))

    @property
    def gap(self) -> np.ndarray:
        """Relative gap ``(upper - lower) / upper`` per frequency (0 where upper is 0)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            g = (self.upper - self.lower) / self.upper
        return np.where(self.upper > 0.0, g, 0.0)


def block_slices(blocks: Sequence[tuple[int, int]]) -> tuple[list[slice], list[slice]]:
    """Row slices of ``M`` (the ``z_i``) and column slices (the ``w_i``) of each block."""
    zs: list[slice] = []
    ws: list[slice] = []
    r = c = 0
    for rows, cols in blocks:
        zs.append(slice(r, r + cols))
        ws.append(slice(c, c + rows))
        r += cols
        c += rows
    return zs, ws


def _check(M: np.ndarray, blocks: Sequence[tuple[int, int]]) -> tuple[np.ndarray, list[tuple[int, int]]]:
    arr = np.asarray(M, dtype=complex)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3:
        raise ValidationError(f"`M` must have shape (n, m) or (nf, n, m), got {np.shape(M)}")
    blk = [(int(r), int(c)) for r, c in blocks]
    if not blk or any(r < 1 or c < 1 for r, c in blk):
        raise ValidationError(f"`blocks` must be a non-empty list of positive (rows, cols), got {blocks!r}")
    n_z, n_w = sum(c for _, c in blk), sum(r for r, _ in blk)
    if arr.shape[1:] != (n_z, n_w):
        raise ValidationError(
            f"`M` must be (sum cols) x (sum rows) = {n_z} x {n_w} for blocks {blk}, got {arr.shape[1:]}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValidationError("`M` must be finite")
    return arr, blk


def sigma_max(A: np.ndarray) -> np.ndarray:
    """Largest singular value of each matrix of a stack ``(..., n, m)``.

    2 x 2 matrices use the closed form on the Gram matrix ``[[p, q], [q*, r]]``,
    ``lambda_max = (p + r) / 2 + sqrt(((p - r) / 2)^2 + |q|^2)``, which has no
    cancellation and is several times faster than a batched SVD of tiny matrices.
    """
    A = np.asarray(A)
    if A.shape[-2:] == (2, 2):
        c0, c1 = A[..., :, 0], A[..., :, 1]
        p = np.sum(np.abs(c0) ** 2, axis=-1)
        r = np.sum(np.abs(c1) ** 2, axis=-1)
        q = np.sum(np.conj(c0) * c1, axis=-1)
        return np.sqrt(0.5 * (p + r) + np.hypot(0.5 * (p - r), np.abs(q)))
    return np.linalg.svd(A, compute_uv=False)[..., 0]


def _scale(M: np.ndarray, logd: np.ndarray, blk: list[tuple[int, int]]) -> np.ndarray:
    """``D_z M D_w^-1`` for log-scalings ``logd`` of shape ``(..., nblocks)`` broadcast with ``M``."""
    z_log = np.concatenate([np.repeat(logd[..., i : i + 1], c, axis=-1) for i, (_, c) in enumerate(blk)], -1)
    w_log = np.concatenate([np.repeat(logd[..., i : i + 1], r, axis=-1) for i, (r, _) in enumerate(blk)], -1)
    return M * np.exp(z_log[..., :, None] - w_log[..., None, :])


def _upper_two(M: np.ndarray, blk: list[tuple[int, int]]) -> np.ndarray:
    """Optimal ``log d_1`` (``d_2 = 1``) per frequency: coarse grid, then golden section."""
    zs, ws = block_slices(blk)
    n12 = np.linalg.norm(M[:, zs[0], ws[1]], axis=(1, 2))
    n21 = np.linalg.norm(M[:, zs[1], ws[0]], axis=(1, 2))
    tiny = 1e-300 + 1e-14 * np.linalg.norm(M, axis=(1, 2))
    # balance the off-diagonal blocks: |d n12| = |n21 / d|
    centre = 0.5 * (np.log(n21 + tiny) - np.log(n12 + tiny))
    grid = np.arange(-_LOG_D_HALF_WIDTH, _LOG_D_HALF_WIDTH + _LOG_D_STEP / 2, _LOG_D_STEP)
    x = centre[:, None] + grid[None, :]

    def f(xv: np.ndarray) -> np.ndarray:
        ld = np.stack([xv, np.zeros_like(xv)], axis=-1)
        return sigma_max(_scale(M[:, None] if xv.ndim == 2 else M, ld, blk))

    k = np.clip(np.argmin(f(x), axis=1), 1, grid.size - 2)
    rows = np.arange(M.shape[0])
    # the minimiser of a convex function lies between the coarse minimum's neighbours
    a, b = x[rows, k - 1], x[rows, k + 1]
    g = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(_GOLDEN_ITERATIONS):
        left = fc <= fd
        # keep [a, d] (left) or [c, b]; the surviving interior point is reused
        a, b = np.where(left, a, c), np.where(left, d, b)
        new = np.where(left, b - g * (b - a), a + g * (b - a))
        fnew = f(new)
        c, d, fc, fd = (np.where(left, new, d), np.where(left, c, new),
                        np.where(left, fnew, fd), np.where(left, fc, fnew))
    return np.stack([0.5 * (a + b), np.zeros_like(a)], axis=-1)


def _osborne(M: np.ndarray, blk: list[tuple[int, int]], sweeps: int = 30) -> np.ndarray:
    """Osborne balancing of the block-norm matrix: a good start for the scaling search."""
    zs, ws = block_slices(blk)
    F = len(blk)
    B = np.array([[np.linalg.norm(M[zs[i], ws[j]]) for j in range(F)] for i in range(F)])
    np.fill_diagonal(B, 0.0)
    B = B + 1e-14 * (np.max(B) + 1e-300)
    logd = np.zeros(F)
    for _ in range(sweeps):
        for i in range(F):
            s = np.exp(logd - logd[i])  # D B D^-1 row i: B_ij d_i / d_j
            row = np.sum(B[i] / s)
            col = np.sum(B[:, i] * s)
            logd[i] += 0.25 * (np.log(col) - np.log(row))
    return logd - logd[-1]


def _upper_many(M: np.ndarray, blk: list[tuple[int, int]]) -> np.ndarray:
    """Scaling search for three or more blocks, one frequency at a time."""
    zs, ws = block_slices(blk)
    F = len(blk)
    out = np.zeros((M.shape[0], F))
    for k, Mk in enumerate(M):

        def fun(x: np.ndarray, Mk: np.ndarray = Mk) -> tuple[float, np.ndarray]:
            ld = np.append(x, 0.0)
            U, s, Vh = np.linalg.svd(_scale(Mk, ld, blk))
            u, v = U[:, 0], Vh[0].conj()
            # d sigma / d log d_i = sigma (|u_i|^2 - |v_i|^2); differentiate log sigma
            grad = np.array([np.sum(np.abs(u[zs[i]]) ** 2) - np.sum(np.abs(v[ws[i]]) ** 2)
                             for i in range(F - 1)])
            return float(np.log(s[0] + 1e-300)), grad

        x0 = _osborne(Mk, blk)[:-1]
        res = minimize(fun, x0, jac=True, method="BFGS", options={"gtol": 1e-10, "maxiter": 500})
        # sigma_max is not smooth where it is repeated; a derivative-free polish covers that case
        res2 = minimize(lambda x, f=fun: f(x)[0], res.x, method="Nelder-Mead",
                        options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000})
        best = res2.x if res2.fun < res.fun else res.x
        out[k, :-1] = best
    return out


def _delta_from_vectors(b: np.ndarray, a: np.ndarray, blk: list[tuple[int, int]]) -> np.ndarray:
    """Structured ``Delta`` with blocks ``b_i a_i^H / (|b_i| |a_i|)`` (unit norm), batched.

    ``b`` are the ``w`` parts (length ``sum rows``), ``a`` the ``z`` parts (``sum cols``).
    A zero part gets a unit first element instead, still a unit-norm block.
    """
    zs, ws = block_slices(blk)
    nf = a.shape[0]
    Delta = np.zeros((nf, b.shape[1], a.shape[1]), dtype=complex)
    for i in range(len(blk)):
        ai, bi = a[:, zs[i]].copy(), b[:, ws[i]].copy()
        for vec in (ai, bi):
            nrm = np.linalg.norm(vec, axis=1)
            small = nrm <= 1e-300
            vec[small, 0] = 1.0
            vec /= np.linalg.norm(vec, axis=1)[:, None]
        Delta[:, ws[i], zs[i]] = bi[:, :, None] * ai.conj()[:, None, :]
    return Delta


def _spectral_radius(A: np.ndarray) -> np.ndarray:
    return np.max(np.abs(np.linalg.eigvals(A)), axis=-1)


def _power_lower(M: np.ndarray, blk: list[tuple[int, int]], rng: np.random.Generator) -> np.ndarray:
    """Packard-Doyle power iteration for complex full blocks; returns its ``Delta``."""
    zs, ws = block_slices(blk)
    nf, nz, nw = M.shape
    b = rng.standard_normal((nf, nw)) + 1j * rng.standard_normal((nf, nw))
    w = rng.standard_normal((nf, nz)) + 1j * rng.standard_normal((nf, nz))
    MH = np.conj(np.swapaxes(M, 1, 2))

    def unit(x: np.ndarray) -> np.ndarray:
        return x / (np.linalg.norm(x, axis=1)[:, None] + 1e-300)

    b, w = unit(b), unit(w)
    a = unit(np.einsum("fij,fj->fi", M, b))
    for _ in range(_POWER_ITERATIONS):
        a = unit(np.einsum("fij,fj->fi", M, b))
        z = np.zeros_like(a)
        for i in range(len(blk)):
            # z_i aligned with a_i, carrying the norm of w_i
            z[:, zs[i]] = a[:, zs[i]] * (np.linalg.norm(w[:, zs[i]], axis=1)
                                         / (np.linalg.norm(a[:, zs[i]], axis=1) + 1e-300))[:, None]
        w = unit(np.einsum("fij,fj->fi", MH, z))
        bn = np.zeros_like(b)
        for i in range(len(blk)):
            bn[:, ws[i]] = w[:, ws[i]] * (np.linalg.norm(a[:, zs[i]], axis=1)
                                          / (np.linalg.norm(w[:, ws[i]], axis=1) + 1e-300))[:, None]
        b = unit(bn)
    return _delta_from_vectors(b, a, blk)


def mu_bounds(M: np.ndarray, blocks: Sequence[tuple[int, int]], *, seed: int = 0) -> MuBound:
    """Upper and lower bounds of mu for complex full blocks, per frequency.

    Parameters
    ----------
    M : array_like
        Complex matrix ``(n_z, n_w)`` or a stack ``(nf, n_z, n_w)`` (one per frequency),
        ``n_z = sum(cols)``, ``n_w = sum(rows)`` (see the module docstring).
    blocks : sequence of (int, int)
        ``(rows, cols)`` of each complex full block ``Delta_i``, in order; use
        ``(1, 1)`` for a complex scalar (times one signal).
    seed : int
        Seed of the power iteration's random start (results are deterministic).

    Returns
    -------
    MuBound
        ``upper``, ``lower`` of shape ``(nf,)`` and scalings ``d`` of shape ``(nf, nblocks)``.

    Raises
    ------
    ValidationError
        If the shapes do not match the blocks or ``M`` is not finite.

    Examples
    --------
    A single complex scalar block: mu is the magnitude.

    >>> import numpy as np
    >>> round(mu_bounds(np.array([[3 + 4j]]), [(1, 1)]).peak, 12)
    5.0

    Two scalar blocks on a rank-one matrix ``a b^H``: mu is ``sum |a_i b_i|``.

    >>> b = mu_bounds(np.outer([1.0, 2.0], [3.0, 1.0]), [(1, 1), (1, 1)])
    >>> round(float(b.upper[0]), 8), round(float(b.lower[0]), 8)
    (5.0, 5.0)
    """
    arr, blk = _check(M, blocks)
    if len(blk) == 1:
        logd = np.zeros((arr.shape[0], 1))
    elif len(blk) == 2:
        logd = _upper_two(arr, blk)
    else:
        logd = _upper_many(arr, blk)
    scaled = _scale(arr, logd, blk)
    U, s, Vh = np.linalg.svd(scaled)
    upper = s[:, 0]
    # rank-one Delta from the top singular pair of the scaled matrix (see module docstring);
    # the scaling commutes with a block-diagonal Delta, so rho(M Delta) = rho(scaled Delta)
    cand = [_spectral_radius(arr @ _delta_from_vectors(Vh[:, 0].conj(), U[:, :, 0], blk))]
    cand.append(_spectral_radius(arr @ _power_lower(arr, blk, np.random.default_rng(seed))))
    if all(r == c for r, c in blk):  # Delta = I is in the structure: rho(M) <= mu
        cand.append(_spectral_radius(arr))
    lower = np.max(np.stack(cand), axis=0)
    # a rho(M Delta) can exceed the exact upper bound by rounding only
    lower = np.minimum(lower, upper)
    return MuBound(upper=upper, lower=lower, d=np.exp(logd))
