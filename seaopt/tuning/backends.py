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

__all__ = ["Plugin", "SQP_OPTIONS", "Solved", "Solvers", "check_plugin", "ipopt_options"]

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

    solution: dict[str, Any]
    stats: dict[str, Any]
    solver: str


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
        self.build_s = 0.0
        self.function(plugin)

    def function(self, plugin: str) -> ca.Function:
        """The CasADi solver of ``plugin`` (built now if it is not yet)."""
        if plugin not in self._built:
            t0 = time.perf_counter()
            options = self._ipopt_options if plugin == "ipopt" else self._sqp_options
            # qpOASES prints its licence banner through Python's stdout whenever a solver is built
            with contextlib.redirect_stdout(io.StringIO()):
                self._built[plugin] = ca.nlpsol("seaopt", plugin, self._nlp, options)
            self.build_s += time.perf_counter() - t0
        return self._built[plugin]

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
            solver = self.function(plugin)
            try:
                solution = solver(**arguments)
                # after a NaN in a callback the SQP leaves no status, and stats() raises
                stats = dict(solver.stats())
            except RuntimeError:  # also a QP its solver rejects outright: the next solver tries
                if last:
                    raise
                continue
            if stats.get("success", False) or last:
                return Solved(solution, stats, _label(plugin, self._sqp_options))
        raise ValueError("no solver to run")  # order() is never empty


def _label(plugin: str, sqp: dict[str, Any]) -> str:
    return "ipopt" if plugin == "ipopt" else f"sqpmethod+{sqp.get('qpsol', 'qpoases')}"
