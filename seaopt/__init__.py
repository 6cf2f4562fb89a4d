"""seaopt: optimisation-based tuning of DOB torque controllers for series-elastic actuators."""

from .errors import ProblemFileError as ProblemFileError
from .errors import SeaoptError as SeaoptError
from .errors import ValidationError as ValidationError
from .evaluate import Evaluation as Evaluation
from .evaluate import evaluate as evaluate
from .loop.controller import BUTTERWORTH2 as BUTTERWORTH2
from .loop.controller import Design as Design
from .loop.controller import QFilter as QFilter
from .loop.model import TABLE1 as TABLE1
from .loop.model import Load as Load
from .loop.model import SEAParams as SEAParams
from .loop.model import lumped_actuator as lumped_actuator
from .loop.model import three_body_actuator as three_body_actuator
from .loop.responses import MAPS as MAPS
from .loop.responses import LoopSpec as LoopSpec
from .loop.responses import frequency_response as frequency_response
from .problem import TuningProblem as TuningProblem
from .problem import load_problem as load_problem
from .requirements import Requirements as Requirements
from .robust.dk_study import DKStudy as DKStudy
from .robust.dk_study import dk_study as dk_study
from .robust.hinf import HinfDOBResult as HinfDOBResult
from .robust.hinf import hinf_dob_design as hinf_dob_design
from .robust.interconnection import RobustSetup as RobustSetup
from .robust.interconnection import robust_setup as robust_setup
from .robust.mu import MuBound as MuBound
from .robust.mu import mu_bounds as mu_bounds
from .robust.mu_nlp import MuNLP as MuNLP
from .robust.mu_study import MuStudy as MuStudy
from .robust.mu_study import mu_study as mu_study
from .robust.uncertainty import LoadRange as LoadRange
from .timedomain.delay_study import DelayStudy as DelayStudy
from .timedomain.delay_study import delay_study as delay_study
from .timedomain.discretize import DiscreteController as DiscreteController
from .timedomain.sampled_loop import DiscreteLoop as DiscreteLoop
from .timedomain.sampled_loop import discrete_loop as discrete_loop
from .timedomain.simulate import SimulationResult as SimulationResult
from .timedomain.simulate import SimulationSpec as SimulationSpec
from .tuning.solve import Tuner as Tuner
from .tuning.solve import TuneResult as TuneResult
from .tuning.solve import tune as tune

__all__ = [
    "BUTTERWORTH2",
    "Design",
    "QFilter",
    "DiscreteController",
    "ProblemFileError",
    "Evaluation",
    "evaluate",
    "TuningProblem",
    "load_problem",
    "SeaoptError",
    "ValidationError",
    "HinfDOBResult",
    "hinf_dob_design",
    "TABLE1",
    "Load",
    "SEAParams",
    "lumped_actuator",
    "three_body_actuator",
    "Requirements",
    "MAPS",
    "LoopSpec",
    "frequency_response",
    "SimulationResult",
    "SimulationSpec",
    "Tuner",
    "TuneResult",
    "tune",
    "DelayStudy",
    "delay_study",
    "DiscreteLoop",
    "discrete_loop",
    "DKStudy",
    "dk_study",
    "LoadRange",
    "MuBound",
    "mu_bounds",
    "MuNLP",
    "MuStudy",
    "mu_study",
    "RobustSetup",
    "robust_setup",
]

__version__ = "0.1.0"
