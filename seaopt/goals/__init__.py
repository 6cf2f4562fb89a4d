"""Goals: one class per kind of requirement, owning its metric, NLP rows, guess, cross-check and output.

See :mod:`seaopt.goals.base` for the protocol and ``docs/adding-a-goal.md`` for a walk-through.
"""

from .bandwidth import Bandwidth as Bandwidth
from .bandwidth import DCGain as DCGain
from .base import BACKOFF as BACKOFF
from .base import Goal as Goal
from .base import Sense as Sense
from .bounds import Bound as Bound
from .bounds import FrequencyBounds as FrequencyBounds
from .effort import LoadedEffort as LoadedEffort
from .effort import NominalEffort as NominalEffort
from .margins import DelayMargin as DelayMargin
from .margins import GainMargin as GainMargin
from .margins import PhaseMargin as PhaseMargin
from .passivity import Passive as Passive
from .peaks import PeakDy as PeakDy
from .peaks import PeakNy as PeakNy
from .peaks import PeakRy as PeakRy
from .poles import DampingMin as DampingMin
from .poles import DecayRateMin as DecayRateMin
from .requirements import REGISTRY as REGISTRY
from .requirements import Requirements as Requirements
from .sensitivity import ComplementaryPeak as ComplementaryPeak
from .sensitivity import DiskMargin as DiskMargin
from .sensitivity import NoiseEffortPeak as NoiseEffortPeak
from .sensitivity import SensitivityPeak as SensitivityPeak
from .step import IAE as IAE
from .step import DisturbancePeak as DisturbancePeak
from .step import DisturbanceRecovery as DisturbanceRecovery
from .step import Overshoot as Overshoot
from .step import RiseTime as RiseTime
from .step import SettlingTime as SettlingTime

__all__ = ["Goal", "Sense", "BACKOFF", "REGISTRY", "Requirements", "PhaseMargin", "DelayMargin", "GainMargin",
           "Bandwidth", "DCGain", "NominalEffort", "LoadedEffort", "PeakRy", "PeakDy", "PeakNy",
           "SensitivityPeak", "ComplementaryPeak", "NoiseEffortPeak", "DiskMargin", "Passive", "Bound",
           "FrequencyBounds", "DampingMin", "DecayRateMin", "Overshoot", "RiseTime", "SettlingTime", "IAE",
           "DisturbancePeak", "DisturbanceRecovery"]
