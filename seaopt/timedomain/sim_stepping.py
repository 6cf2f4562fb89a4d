"""The simulator's time stepping: one compiled CasADi update per sample, evaluated chunk by chunk.

- *Timing.* At ``t_k`` the torque is measured (``y_m = y + n``), the controller output ``u_k``
  computed and pushed into a delay line of ``delay_samples`` samples; the plant receives
  ``clip(u_{k-n}, +-torque_limit)`` from ``t_k + computation_delay_s`` on (before that, the
  previous command), exactly integrated (:func:`seaopt.timedomain.sim_plant.zoh_matrices`). The
  input disturbance and input noise are torques on the motor and bypass the limiter; ``tau_m``
  reports the saturated command only. The nonlinear torques (friction, saturated command) and
  the noise are inputs held over each (sub)step; the command, its saturation and the noise are
  constant over a sample anyway, so without friction the run is exact (to rounding) for the
  sampled loop.
- *Speed.* The per-sample update (plant, friction, limiter, controller, delay line) is one
  CasADi function with every matrix a parameter, ``mapaccum``-ed over chunks of 5,000
  samples, compiled once per loop structure (sizes, delay, substeps, friction law) by gcc
  (``jit``), cached for the process, and evaluated on numpy buffers (``Function.buffer``:
  CasADi's generic argument conversion costs ~0.1 us per number, more than the stepping).
  There is no per-sample Python loop, and no separate linear path is needed. Measured on the
  2-core development machine, the report's 800,000-sample chirp with noise and friction:
  0.33 s of stepping plus a one-off 0.6 s compilation; the CasADi VM (``jit=False``, or the
  fall-back when compiling fails) 1.4 s.
"""

from __future__ import annotations

import functools
import math
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ..errors import SeaoptError
from .sim_friction import clip, friction_torques

__all__ = ["CHUNK", "OUTPUTS", "Progress", "UpdateKey", "layout", "pack", "chunk_function", "run_chunks"]

CHUNK = 5000  # samples per compiled call: larger chunks compile slower and run no faster
#: per-sample outputs of the update, in the order of the columns :func:`run_chunks` returns
OUTPUTS = ("y", "y_m", "u", "tau_m", "friction", "dq_m", "dq_l")
_PROGRESS_AFTER_S = 2.0  # automatic progress lines once a run has taken this long
_JIT_OPTIONS: dict[str, Any] = {"flags": ["-O2"], "verbose": False}  # CasADi's shell compiler (gcc)
#: progress lines on stderr (``True``; ``None``: only after 2 s; ``False``: never), or a callback
Progress = bool | Callable[[int, int], None] | None


class UpdateKey(NamedTuple):
    """Structure of the update function (everything but the numbers): sizes, indices, friction law."""

    n_p: int
    i_m: int
    i_l: int
    n_c: int
    n_delay: int
    substeps: int
    friction: str


Layout = tuple[tuple[str, int, int], ...]


def layout(n_p: int, n_c: int, m: int) -> Layout:
    """Names and shapes of the parameter vector of the update function (plant, controller, ``m`` substeps)."""
    return (("Ad", n_p, n_p), ("b_tot", n_p, 1), ("b_load", n_p, 1), ("b_prev", n_p, m), ("b_now", n_p, m),
            ("c", 1, n_p), ("Ac", n_c, n_c), ("Bc", n_c, 2), ("Cc", 1, n_c), ("Dc", 1, 2), ("scalars", 4, 1))


def pack(values: dict[str, np.ndarray], lay: Layout) -> np.ndarray:
    """The named matrices as one parameter vector, column-major in the order of ``lay``."""
    return np.concatenate([np.asarray(values[k], float).reshape(r, c, order="F").ravel(order="F")
                           for k, r, c in lay])


def _unpack(theta: ca.SX, lay: Layout) -> dict[str, ca.SX]:
    out, k = {}, 0
    for name, r, c in lay:
        out[name] = ca.reshape(theta[k : k + r * c], r, c)
        k += r * c
    return out


def _update(key: UpdateKey) -> ca.Function:
    """One sample ``(z, [r, tau_dist, n], theta) -> (z_next, outputs)``, outputs :data:`OUTPUTS`."""
    lay = layout(key.n_p, key.n_c, key.substeps)
    z = ca.SX.sym("z", key.n_p + key.n_c + key.n_delay + 1)
    p = ca.SX.sym("p", 3)
    theta = ca.SX.sym("theta", sum(r * c for _, r, c in lay))
    th = _unpack(theta, lay)
    x, xc = z[: key.n_p], z[key.n_p : key.n_p + key.n_c]
    n_x = key.n_p + key.n_c  # the delay line follows plant and controller states (slices of z stay columns)
    buf, a_prev = z[n_x : n_x + key.n_delay], z[-1]
    y = ca.mtimes(th["c"], x)
    v = ca.vertcat(p[0], y + p[2])
    u = ca.mtimes(th["Cc"], xc) + ca.mtimes(th["Dc"], v)
    a = clip(buf[-1] if key.n_delay else u, th["scalars"][2])
    f_sum: Any = 0.0
    for j in range(key.substeps):
        held = th["b_tot"] * p[1] + th["b_prev"][:, j] * a_prev + th["b_now"][:, j] * a
        x_free = ca.mtimes(th["Ad"], x) + held
        f_m, f_l = friction_torques(key.friction, key.i_m, key.i_l, th, x, x_free)
        x = x_free + th["b_tot"] * f_m + th["b_load"] * f_l
        f_sum = f_sum + f_m
    line = [u, z[n_x : n_x + key.n_delay - 1]] if key.n_delay else []  # the delay line shifted by one
    z_next = ca.vertcat(x, ca.mtimes(th["Ac"], xc) + ca.mtimes(th["Bc"], v), *line, a)
    outputs = ca.vertcat(y, v[1], u, a, f_sum / key.substeps, z[key.i_m], z[key.i_l])
    return ca.Function("sea_update", [z, p, theta], [z_next, outputs])


@functools.lru_cache(maxsize=32)
def chunk_function(key: UpdateKey, jit: bool | None) -> tuple[ca.Function, str]:
    """The update ``mapaccum``-ed over :data:`CHUNK` samples, compiled if possible; cached per structure.

    Returns
    -------
    function : casadi.Function
        ``(z0, P, theta) -> (z_end, Y)`` over one chunk.
    backend : str
        ``"casadi-jit"`` or ``"casadi-vm"``.

    Raises
    ------
    SeaoptError
        If compiling fails and ``jit`` is ``True`` (``None`` falls back to the VM).
    """
    F = _update(key)
    z0, theta = ca.MX.sym("z0", F.size1_in(0)), ca.MX.sym("theta", F.size1_in(2))
    P = ca.MX.sym("P", 3, CHUNK)
    Z, Y = F.mapaccum("sea_chunk", CHUNK)(z0, P, theta)
    args, res = [z0, P, theta], [Z[:, -1], Y]
    if jit is False:
        return ca.Function("sea_sim", args, res), "casadi-vm"
    # the shared object is loaded when the Function is built; the sources are removed here, not by CasADi
    with tempfile.TemporaryDirectory(prefix="seaopt_jit_", ignore_cleanup_errors=True) as tmp:
        opts: dict[str, Any] = {"jit": True, "compiler": "shell", "jit_cleanup": False,
                                "jit_options": {**_JIT_OPTIONS, "cleanup": False, "directory": tmp + "/"}}
        try:
            return ca.Function("sea_sim", args, res, opts), "casadi-jit"
        except RuntimeError as err:
            if jit:
                raise SeaoptError(f"compiling the simulation failed (`simulation.jit`): {err}") from err
    return ca.Function("sea_sim", args, res), "casadi-vm"


def run_chunks(
    fn: ca.Function, z0: np.ndarray, theta: np.ndarray, P: np.ndarray, n: int, progress: Progress,
    bound: float = math.inf,
) -> np.ndarray:
    """Evaluate chunk after chunk on numpy buffers, the final state carried over.

    Stops after the first chunk in which the torque ``y`` leaves ``[-bound, bound]`` or an output
    is not finite (the run has diverged: what follows carries no information and may overflow);
    the outputs of the chunks not run are NaN.

    Parameters
    ----------
    fn : casadi.Function
        From :func:`chunk_function`.
    z0, theta : numpy.ndarray
        Initial state and the packed parameters (:func:`pack`).
    P : numpy.ndarray
        Per-sample inputs ``[r, d + input noise, measurement noise]``, shape ``(n_padded, 3)``
        with ``n_padded`` a multiple of :data:`CHUNK`, C order.
    n : int
        Samples of the run (the rest is padding), for the progress lines.
    progress : bool, callable or None
        As :func:`seaopt.timedomain.simulate.simulate`'s.
    bound : float
        Largest ``|y|`` [N m] of a run that has not diverged (default: only non-finite values stop).

    Returns
    -------
    numpy.ndarray
        The outputs :data:`OUTPUTS`, shape ``(n_padded, 7)``; NaN after a diverged chunk.
    """
    Y = np.zeros((P.shape[0], len(OUTPUTS)))
    zin, zout = z0.copy(), np.zeros_like(z0)
    buf, evaluate = fn.buffer()
    bind: Any = buf  # CasADi's stubs miss the one-argument memoryview form of set_arg/set_res
    bind.set_arg(0, _view(zin))
    bind.set_arg(2, _view(theta))
    bind.set_res(0, _view(zout))
    start, n_chunks, reported = time.perf_counter(), P.shape[0] // CHUNK, -1
    for k in range(n_chunks):
        bind.set_arg(1, _view(P[k * CHUNK : (k + 1) * CHUNK]))
        bind.set_res(1, _view(Y[k * CHUNK : (k + 1) * CHUNK]))
        evaluate()
        if buf.ret() != 0:
            raise SeaoptError(f"the simulation update failed in chunk {k} (CasADi return code {buf.ret()})")
        zin[:] = zout
        reported = _report(progress, min((k + 1) * CHUNK, n), n, time.perf_counter() - start, reported)
        block = Y[k * CHUNK : (k + 1) * CHUNK]
        if not (np.all(np.abs(block[:, 0]) <= bound) and np.all(np.isfinite(block))):
            Y[(k + 1) * CHUNK :] = math.nan
            break
    return Y


def _view(a: np.ndarray) -> memoryview:
    """Flat view of a C-contiguous block (its rows are the columns CasADi expects)."""
    return memoryview(a.reshape(-1))  # type: ignore[arg-type]


def _report(progress: Progress, done: int, total: int, elapsed: float, reported: int) -> int:
    """Progress callback, or a line on stderr every 10 % (always with ``True``, after 2 s with ``None``)."""
    if callable(progress):
        progress(done, total)
        return reported
    decile = 10 * done // total
    if progress is False or decile == reported or (progress is None and elapsed < _PROGRESS_AFTER_S):
        return reported
    msg = f"seaopt.timedomain.simulate: {100 * done // total:3d} % ({done}/{total} samples, {elapsed:.1f} s)"
    print(msg, file=sys.stderr)
    return decile
