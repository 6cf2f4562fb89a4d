"""Generic state-space tools for the python-control route: minimal realisations and frequency responses.

Nothing here knows the SEA; :mod:`seaopt.loop.systems` builds the block diagram with them.
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import numpy as np
from scipy.linalg import matrix_balance

from .poly import real_coeffs

__all__ = ["realise", "balance", "state_space_response", "channel_response", "modal_response",
           "MODAL_COND_MAX"]

#: eigenvector condition number above which :func:`modal_response` solves as
#: :func:`state_space_response` does (a near-defective ``A`` makes the modal sum inaccurate)
MODAL_COND_MAX = 1e8


def _observable_form(
    nums: Sequence[Sequence[float]], den: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Observable canonical form of ``[nums[0], nums[1], ...] / den`` (one output)."""
    d = real_coeffs(den)
    order = len(d) - 1
    a = d / d[0]
    B = np.zeros((order, len(nums)))
    D = np.zeros((1, len(nums)))
    for j, num in enumerate(nums):
        b = real_coeffs(num) / d[0]
        if len(b) > order + 1:
            raise ValueError(f"channel {j} is improper: numerator degree {len(b) - 1} > {order}")
        b = np.concatenate([np.zeros(order + 1 - len(b)), b])
        D[0, j] = b[0]
        B[:, j] = b[1:] - b[0] * a[1:]
    A = np.zeros((order, order))
    C = np.zeros((1, order))
    if order:
        A[:, 0] = -a[1:]
        A[: order - 1, 1:] = np.eye(order - 1)
        C[0, 0] = 1.0
    return A, B, C, D


def _append_rate_output(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    rate_inputs: Sequence[str | None],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Add ``ydot = C A x + C B u + D udot`` as a second output (see :func:`realise`)."""
    if len(rate_inputs) != B.shape[1]:
        raise ValueError(f"need one rate-input name per input, got {list(rate_inputs)!r}")
    extra: list[str] = []
    D_rate = []
    for j, rate_name in enumerate(rate_inputs):
        if rate_name is None:
            if D[0, j] != 0.0:
                raise ValueError(f"channel {j} has direct feedthrough; name its derivative input")
            continue
        extra.append(rate_name)
        D_rate.append(D[0, j])
    k = len(extra)
    B2 = np.hstack([B, np.zeros((B.shape[0], k))])
    C2 = np.vstack([C, C @ A])
    D2 = np.block([[D, np.zeros((1, k))], [C @ B, np.asarray(D_rate).reshape(1, k)]])
    return A, B2, C2, D2, extra


def realise(
    nums: Sequence[Sequence[float]],
    den: Sequence[float],
    inputs: Sequence[str],
    output: str,
    *,
    rate_output: str | None = None,
    rate_inputs: Sequence[str | None] = (),
    name: str | None = None,
) -> ct.StateSpace:
    """Minimal realisation of a multi-input single-output system with one denominator.

    ``y = sum_j nums[j] / den * u_j`` in observable canonical form, balanced by
    an exact diagonal (power-of-two) state scaling. The realisation is minimal
    when ``den`` has no root shared by every numerator.

    Parameters
    ----------
    nums : sequence of coefficient sequences
        One numerator per input, highest power first; each of degree <= ``deg den``.
    den : sequence of float
        Common denominator, highest power first.
    inputs : sequence of str
        Input names, one per numerator.
    output : str
        Output name.
    rate_output : str, optional
        If given, add the exact time derivative ``ydot = C A x + C B u + D udot``
        as a second output.
    rate_inputs : sequence of str or None
        With ``rate_output``: for each input, the name of its time derivative,
        appended as an extra input feeding ``ydot`` through ``D``; ``None`` where
        the channel is strictly proper (``D = 0``) and no derivative is needed.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    ValueError
        If a channel is improper, or a channel marked strictly proper has
        direct feedthrough.

    Examples
    --------
    >>> sys = realise([[1.0]], [2.0, 4.0], ["u"], "y", rate_output="ydot", rate_inputs=[None])
    >>> np.round(sys(1j), 12).ravel().tolist()  # y = u / (2 s + 4) and ydot = s y at s = 1j
    [(0.2-0.1j), (0.1+0.2j)]
    """
    A, B, C, D = balance(*_observable_form(nums, den))
    in_names, out_names = list(inputs), [output]
    if rate_output is not None:
        A, B, C, D, extra = _append_rate_output(A, B, C, D, rate_inputs)
        in_names += extra
        out_names.append(rate_output)
    return ct.ss(A, B, C, D, inputs=in_names, outputs=out_names, name=name)


def balance(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact state scaling ``x = T z``, ``T`` diagonal with powers of two, balancing ``A``.

    No rounding error is introduced; the transfer function is unchanged (see
    the module docstring for why it matters).
    """
    if A.size == 0:
        return A, B, C, D
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    return A * scale[None, :] / scale[:, None], B / scale[:, None], C * scale[None, :], D


def _matrices(
    sys: ct.StateSpace, channel: tuple[int | str, int | str] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of ``sys`` as float arrays, of the ``(output, input)`` channel alone if given."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    if channel is None:
        return A, B, C, D
    out, inp = channel
    i = sys.output_labels.index(out) if isinstance(out, str) else out
    j = sys.input_labels.index(inp) if isinstance(inp, str) else inp
    return A, B[:, j : j + 1], C[i : i + 1], D[i : i + 1, j : j + 1]


def state_space_response(
    sys: ct.StateSpace, s: np.ndarray, channel: tuple[int | str, int | str] | None = None
) -> np.ndarray:
    """Frequency response ``C (sI - A)^-1 B + D`` of ``sys`` at the complex points ``s``.

    One batched LU solve per point (python-control's ``sys(s)`` makes one slycot call per point),
    and with ``channel`` only for the one input column needed.

    Parameters
    ----------
    sys : control.StateSpace
        The system.
    s : numpy.ndarray
        Complex points [rad/s, or the system's normalised unit], shape ``(n_s,)``: ``1j * omega``
        for the frequency response at ``omega``, ``0`` for the DC gain.
    channel : (int or str, int or str), optional
        ``(output, input)`` by index or signal label: return that channel only.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_s, n_outputs, n_inputs)``; ``(n_s,)`` with ``channel``.

    Examples
    --------
    >>> sys = ct.ss([[-2.0]], [[1.0]], [[2.0]], [[0.0]], inputs="u", outputs="y")
    >>> state_space_response(sys, np.array([0.0, 2j]), channel=("y", "u")).round(6)
    array([1. +0.j , 0.5-0.5j])
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    A, B, C, D = _matrices(sys, channel)
    n = A.shape[0]
    if n == 0:
        h = np.broadcast_to(D.astype(complex), (s.size, *D.shape)).copy()
    else:
        M = s[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
        h = C @ np.linalg.solve(M, np.broadcast_to(B, (s.size, *B.shape))) + D
    return h[:, 0, 0] if channel is not None else h


def modal_response(
    sys: ct.StateSpace, s: np.ndarray, channel: tuple[int | str, int | str] | None = None
) -> np.ndarray:
    """:func:`state_space_response` through the eigenvectors of ``A``: for scans, ten times faster.

    ``C (sI - A)^-1 B + D = (C V) diag(1 / (s - lambda)) (V^-1 B) + D`` costs one eigendecomposition
    and then ``n`` divisions per point instead of an LU solve per point. Its error grows with the
    condition number of ``V`` and where the response is a near-cancellation of its modes (about
    3e-8 relative at 1e-3 rad/s on the report's transparency loop, against 1e-13 for the solves),
    so callers use it to *locate* a peak or a crossing on a dense grid and then refine and report
    on :func:`state_space_response`. Above :data:`MODAL_COND_MAX` it is :func:`state_space_response`.
    Arguments and shapes as there.
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    A, B, C, D = _matrices(sys, channel)
    if A.shape[0] == 0:
        return state_space_response(sys, s, channel)
    lam, V = np.linalg.eig(A)
    if not np.linalg.cond(V) <= MODAL_COND_MAX:
        return state_space_response(sys, s, channel)
    left, right = C @ V, np.linalg.solve(V, B)  # (p, n) and (n, m)
    residues = (left.T[:, :, None] * right[:, None, :]).reshape(lam.size, -1)  # (n, p m)
    # 1 / d = conj(d) / |d|^2 in real arithmetic: a sixth of the time of numpy's complex division
    d_re, d_im = s.real[:, None] - lam.real[None, :], s.imag[:, None] - lam.imag[None, :]
    g = 1.0 / (d_re * d_re + d_im * d_im)
    a, b = d_re * g, d_im * g
    r_re, r_im = residues.real, residues.imag
    h = (a @ r_re + b @ r_im + 1j * (a @ r_im - b @ r_re)).reshape(s.size, *D.shape) + D
    return h[:, 0, 0] if channel is not None else h


def channel_response(sys: ct.StateSpace, out: str, inp: str, omega: np.ndarray) -> np.ndarray:
    """One channel ``C_i (j omega I - A)^-1 B_j + D_ij`` of ``sys``, shape ``(n_omega,)``.

    :func:`state_space_response` of the labelled channel at ``s = j omega``; ``omega`` in rad/s.
    """
    return state_space_response(sys, 1j * np.atleast_1d(np.asarray(omega, dtype=float)), (out, inp))


