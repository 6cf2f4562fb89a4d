"""The NLP solvers behind a built tuning problem: an SQP first, IPOPT when it does not converge.

A tuning NLP has a handful of decision variables and tens to hundreds of sampled rows. On
such problems CasADi's ``sqpmethod`` with the active-set QP solver qpOASES converges in fewer
iterations than IPOPT's interior point, each of them cheaper (``benchmarks/solvers.py``,
``benchmarks/pipeline.py``): on every file in ``problems/``, from the gridded start, it took 2
to 4 times less time. It also lands *on* the active rows, where IPOPT stops inside its
``bound_relax_factor`` (1e-8) of them; the two agree to about 1e-9 once IPOPT's relaxation is
switched off.

IPOPT stays the solver of record for everything the SQP cannot vouch for: when the SQP does
not report convergence (iteration limit, a QP it cannot solve, a step too short, an
exception), the same solve is repeated by IPOPT from the same start, and IPOPT's verdict is
the one kept, including local infeasibility, which only IPOPT's restoration phase gives
evidence of. IPOPT is built on first use, so a problem the SQP solves never pays its build.
"""

from __future__ import annotations

import contextlib
import io
import time
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

__all__ = ["Plugin", "SQP_OPTIONS", "Evaluation", "Solved", "Solvers", "check_plugin", "ipopt_options"]

Plugin = Literal["sqpmethod", "ipopt"]

#: CasADi sqpmethod with qpOASES, silent. Stationarity to IPOPT's ``tol`` of 1e-10; the rows to
#: 1e-8, the violation IPOPT's ``bound_relax_factor`` allows and the goals' back-off (1e-6 of each
#: level) absorbs: the step goals' rows, built from a ladder of matrix squarings, do not resolve much
#: below it (a settling level of 20 s on paper_step stalled at 4e-9-2e-8 for 20 iterations at 1e-10)
SQP_OPTIONS: dict[str, Any] = {
    "qpsol": "qpoases",
    "qpsol_options": {"printLevel": "none", "error_on_fail": False},
    "print_iteration": False,
    "print_header": False,
    "print_status": False,
    "print_time": False,
    "error_on_fail": False,
    # its line search tries points where a step response overflows; IPOPT's does so silently too
    "show_eval_warnings": False,
    "tol_pr": 1e-8,
    "tol_du": 1e-10,
    # the solves that converge take 2-11 iterations, 22-26 on paper_poles; one that has not by 30
    # rarely does (warm starts at a vertex of another problem cycle to any limit): IPOPT takes over
    "max_iter": 30,
}


def check_plugin(plugin: str) -> None:
    """Raise ``ValueError`` unless ``plugin`` names one of the solvers (:data:`Plugin`)."""
    if plugin not in ("sqpmethod", "ipopt"):
        raise ValueError(f"plugin must be 'sqpmethod' or 'ipopt', got {plugin!r}")


def ipopt_options(mode: str, extra: dict[str, Any]) -> dict[str, Any]:
    """CasADi options of the IPOPT solver in ``mode`` (``"rule"`` or ``"free"``), ``extra`` on top."""
    return {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.max_iter": 500,
        # adaptive barrier updates: 8 instead of 22 iterations on the paper problem and the
        # same optima on the whole catalogue; in mode "free" it stopped at a worse KKT point
        # of the paper problem (objective 0.03032 vs 0.02999), so that mode stays monotone
        "ipopt.mu_strategy": "adaptive" if mode == "rule" else "monotone",
        # AMD, not MUMPS's automatic ordering: IPOPT's own work a quarter to a third less on the
        # larger NLPs (paper_step 20 -> 14 ms per tune), the same iterations and designs
        "ipopt.mumps_pivot_order": 0,
        **{k if k.startswith("ipopt.") else f"ipopt.{k}": v for k, v in extra.items()},
    }


@dataclass(frozen=True)
class Solved:
    """One solve's outputs and statistics, and which solver produced them.

    The caller times the solve (:meth:`seaopt.tuning.nlp.TuningNLP.solve`, without the build of
    a solver made on first use: :attr:`Solvers.build_s`).
    """

    solution: dict[str, np.ndarray]
    stats: dict[str, Any]
    solver: str


#: the statistics CasADi adds up over a memory's calls
_COUNTERS = ("n_call_", "t_wall_", "t_proc_")


class Evaluation:
    """A CasADi function called through its buffer (:meth:`casadi.Function.buffer`).

    A call with numpy arrays converts each of them to a CasADi matrix and each output back,
    ~25 us apiece: 0.4 ms of a 3 ms solve of the paper problem. The buffer reads the arrays and
    writes the outputs in place. The buffer has its own solver memory, so its statistics are
    :meth:`stats`, not the function's; its call counters and timers run on across calls, and
    :meth:`stats` gives them per call.

    Parameters
    ----------
    function : casadi.Function
        A function of dense inputs and outputs (an ``nlpsol`` solver).
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buffer, self._evaluate = function.buffer()
        self._names = function.name_in()
        self._sizes = [function.nnz_in(i) for i in range(function.n_in())]
        self._defaults = [np.full(n, function.default_in(i)) for i, n in enumerate(self._sizes)]
        self._out_names = function.name_out()
        self._outputs = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._counted: dict[str, float] = {}  # the counters as of the last call read by stats()
        self._last: dict[str, Any] | None = None
        for i, out in enumerate(self._outputs):
            # CasADi's stub asks for a size too; the binding takes it from the buffer and refuses one
            self._buffer.set_res(i, out.data)  # type: ignore[call-arg]

    def __call__(self, **arguments: Any) -> dict[str, np.ndarray]:
        """Evaluate at ``arguments`` (by input name; a number fills its input, a missing one is the default).

        Raises
        ------
        ValueError
            If an argument is not an input of the function or has the wrong number of entries.
        RuntimeError
            What the function raises (e.g. a QP solver told to fail loudly).
        """
        unknown = set(arguments) - set(self._names)
        if unknown:
            raise ValueError(f"not an input of {self.function.name()}: {sorted(unknown)}")
        kept = [self._input(i, arguments.get(name)) for i, name in enumerate(self._names)]
        for i, value in enumerate(kept):  # the buffer holds pointers into them until the call returns
            self._buffer.set_arg(i, value.data)  # type: ignore[call-arg]
        self._last = None
        self._evaluate()
        return {name: out.copy() for name, out in zip(self._out_names, self._outputs, strict=True)}

    def stats(self) -> dict[str, Any]:
        """The statistics of the last call (``return_status``, ``success``, ``iter_count``, timings).

        The counters (``n_call_*``) and timers (``t_wall_*``, ``t_proc_*``) are those since the
        previous call whose statistics were read.
        """
        if self._last is None:
            total = dict(self._buffer.stats())
            counters = {k: float(v) for k, v in total.items() if k.startswith(_COUNTERS)}
            self._last = {**total, **{k: v - self._counted.get(k, 0.0) for k, v in counters.items()}}
            self._counted = counters
        return self._last

    def _input(self, i: int, value: Any) -> np.ndarray:
        if value is None:
            return self._defaults[i]
        v = np.ascontiguousarray(np.asarray(value, dtype=float).ravel(order="F"))
        if v.size == 1 and self._sizes[i] != 1:
            return np.full(self._sizes[i], float(v[0]))
        if v.size != self._sizes[i]:
            raise ValueError(f"`{self._names[i]}` has {v.size} entries, expected {self._sizes[i]}")
        return v


class Solvers:
    """The solvers of one NLP, run in order until one converges.

    Parameters
    ----------
    nlp : dict
        CasADi NLP (``x``, ``p``, ``f``, ``g``).
    plugin : {"sqpmethod", "ipopt"}
        ``"sqpmethod"``: the SQP first, IPOPT after it when it does not converge (unless
        ``fallback`` is false); ``"ipopt"``: IPOPT alone.
    ipopt : dict
        Full CasADi options of the IPOPT solver (:func:`ipopt_options`).
    sqp : dict, optional
        Options of the SQP (default :data:`SQP_OPTIONS`).
    fallback : bool
        Whether IPOPT repeats a solve the SQP did not converge on.

    Attributes
    ----------
    build_s : float
        Time spent building solvers so far [s], including IPOPT's on its first use.
    """

    def __init__(self, nlp: dict[str, Any], plugin: Plugin, ipopt: dict[str, Any],
                 sqp: dict[str, Any] | None = None, fallback: bool = True) -> None:
        check_plugin(plugin)
        self.plugin = plugin
        self.fallback = fallback
        self._nlp = nlp
        self._ipopt_options = ipopt
        self._sqp_options = {"print_time": False, **(SQP_OPTIONS if sqp is None else sqp)}
        self._built: dict[str, ca.Function] = {}
        self._evaluations: dict[str, Evaluation] = {}
        self.build_s = 0.0
        self.function(plugin)

    def function(self, plugin: str) -> ca.Function:
        """The CasADi solver of ``plugin`` (built now if it is not yet)."""
        if plugin not in self._built:
            t0 = time.perf_counter()
            options = self._ipopt_options if plugin == "ipopt" else self._sqp_options
            # qpOASES prints its licence banner through Python's stdout whenever a solver is built
            with contextlib.redirect_stdout(io.StringIO()):  # and again for the buffer's own solver memory
                self._built[plugin] = ca.nlpsol("seaopt", plugin, self._nlp, options)
                self._evaluations[plugin] = Evaluation(self._built[plugin])
            self.build_s += time.perf_counter() - t0
        return self._built[plugin]

    def evaluation(self, plugin: str) -> Evaluation:
        """The solver of ``plugin`` behind its call buffer (built now if it is not yet)."""
        self.function(plugin)
        return self._evaluations[plugin]

    def stats(self, plugin: str) -> dict[str, Any]:
        """Statistics of the last solve by ``plugin`` (through :meth:`solve`)."""
        return self.evaluation(plugin).stats()

    def order(self) -> tuple[str, ...]:
        """The solvers a solve tries, first to last."""
        if self.plugin == "ipopt":
            return ("ipopt",)
        return ("sqpmethod", "ipopt") if self.fallback else ("sqpmethod",)

    def solve(self, **arguments: Any) -> Solved:
        """Solve with ``arguments`` (``x0``, ``p``, ``lbx``, ...), each solver in :meth:`order`."""
        order = self.order()
        for plugin in order:
            last = plugin == order[-1]
            solver = self.evaluation(plugin)
            try:
                solution = solver(**arguments)
                # after a NaN in a callback the SQP leaves no status, and stats() raises
                stats = solver.stats()
            except RuntimeError:  # also a QP its solver rejects outright: the next solver tries
                if last:
                    raise
                continue
            if stats.get("success", False) or last:
                return Solved(solution, stats, _label(plugin, self._sqp_options))
        raise ValueError("no solver to run")  # order() is never empty


def _label(plugin: str, sqp: dict[str, Any]) -> str:
    return "ipopt" if plugin == "ipopt" else f"sqpmethod+{sqp.get('qpsol', 'qpoases')}"
