"""The status vocabulary of a tuning result, and IPOPT's return codes mapped onto solver outcomes.

The solver's own verdict and seaopt's are kept apart: IPOPT's ``return_status`` is
kept verbatim and normalised through :data:`IPOPT_STATUS` into an *outcome*; the
*status* of a result is seaopt's verdict after the exact check and the cross-check.
"""

from __future__ import annotations

from typing import Literal

__all__ = ["Status", "OPTIMAL", "FEASIBLE", "INFEASIBLE", "SOLVER_FAILURE", "CHECK_FAILED", "STATUSES",
           "IPOPT_STATUS", "PROVEN_INFEASIBLE", "outcome"]

Status = Literal["optimal", "feasible", "infeasible", "solver_failure", "check_failed"]

#: IPOPT converged, every goal holds exactly in every scenario, python-control agrees
OPTIMAL: Status = "optimal"
#: a design that meets every goal exactly, python-control agreeing, but not shown optimal: the solver
#: failed or converged elsewhere (the best exactly feasible design evaluated is returned), or its
#: picture of the objective's crossings was wrong
FEASIBLE: Status = "feasible"
#: no design meets the goals: proven by an exact bound (``TuneResult.proven``), or none was found
#: from any start (the message gives the evidence: starts tried, least-violating design)
INFEASIBLE: Status = "infeasible"
#: the NLP solver stopped without converging
SOLVER_FAILURE: Status = "solver_failure"
#: the solver converged but the exact check or the cross-check rejects the design
CHECK_FAILED: Status = "check_failed"
STATUSES: tuple[Status, ...] = (OPTIMAL, FEASIBLE, INFEASIBLE, SOLVER_FAILURE, CHECK_FAILED)

#: return status of a solve that an exact bound shows infeasible before IPOPT runs
PROVEN_INFEASIBLE = "Exact_Bound_Infeasible"

#: IPOPT return_status -> normalised solver outcome (cvxpy's IPOPT.STATUS_MAP in spirit)
IPOPT_STATUS: dict[str, str] = {
    "Solve_Succeeded": "solved",
    "Solved_To_Acceptable_Level": "inaccurate",  # never plain success
    "Infeasible_Problem_Detected": "infeasible",
    PROVEN_INFEASIBLE: "infeasible",  # a goal's exact certificate, before IPOPT runs
    "Search_Direction_Becomes_Too_Small": "failure",
    "Diverging_Iterates": "failure",
    "User_Requested_Stop": "failure",
    "Feasible_Point_Found": "inaccurate",
    "Maximum_Iterations_Exceeded": "failure",
    "Restoration_Failed": "failure",
    "Error_In_Step_Computation": "failure",
    "Maximum_CpuTime_Exceeded": "failure",
    "Maximum_WallTime_Exceeded": "failure",  # the tune's time budget (``time_limit_s``)
    "Not_Enough_Degrees_Of_Freedom": "failure",
    "Invalid_Problem_Definition": "failure",
    "Invalid_Option": "failure",
    "Invalid_Number_Detected": "failure",
}


def outcome(return_status: str) -> str:
    """Normalised outcome of a solver's ``return_status``: solved, inaccurate, infeasible or failure."""
    return IPOPT_STATUS.get(return_status, "failure")
