"""seaopt: optimisation-based tuning of DOB torque controllers for series-elastic actuators.

The core API is re-exported here; the studies live in their subpackages
(:mod:`seaopt.robust`, :mod:`seaopt.timedomain`) and the output in :mod:`seaopt.report`
and :mod:`seaopt.plots`.
"""

from .errors import ProblemFileError as ProblemFileError
from .errors import SeaoptError as SeaoptError
from .errors import ValidationError as ValidationError
from .evaluate import Evaluation as Evaluation
from .evaluate import evaluate as evaluate
from .goals import REGISTRY as REGISTRY
from .goals import Goal as Goal
from .goals import Requirements as Requirements
from .loop.controller import BUTTERWORTH2 as BUTTERWORTH2
from .loop.controller import Design as Design
from .loop.controller import QFilter as QFilter
from .loop.maps import MAPS as MAPS
from .loop.model import TABLE1 as TABLE1
from .loop.model import Load as Load
from .loop.model import SEAParams as SEAParams
from .loop.responses import LoopSpec as LoopSpec
from .loop.responses import frequency_response as frequency_response
from .problem import TuningProblem as TuningProblem
from .problem import load_problem as load_problem
from .problem import problem_from_dict as problem_from_dict
from .tuning.result import TuneResult as TuneResult
from .tuning.solve import Tuner as Tuner
from .tuning.solve import tune as tune
from .tuning.status import CHECK_FAILED as CHECK_FAILED
from .tuning.status import FEASIBLE as FEASIBLE
from .tuning.status import INFEASIBLE as INFEASIBLE
from .tuning.status import OPTIMAL as OPTIMAL
from .tuning.status import SOLVER_FAILURE as SOLVER_FAILURE
from .tuning.status import STATUSES as STATUSES

__all__ = [
    "tune",
    "evaluate",
    "load_problem",
    "problem_from_dict",
    "Tuner",
    "TuneResult",
    "Evaluation",
    "TuningProblem",
    "Requirements",
    "Goal",
    "REGISTRY",
    "Design",
    "QFilter",
    "BUTTERWORTH2",
    "SEAParams",
    "TABLE1",
    "Load",
    "LoopSpec",
    "MAPS",
    "frequency_response",
    "OPTIMAL",
    "FEASIBLE",
    "INFEASIBLE",
    "SOLVER_FAILURE",
    "CHECK_FAILED",
    "STATUSES",
    "SeaoptError",
    "ProblemFileError",
    "ValidationError",
]

__version__ = "0.1.0"
