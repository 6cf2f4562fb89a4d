"""Goals: one class per kind of requirement, owning its metric, NLP rows, guess, cross-check and output.

See :mod:`seaopt.goals.base` for the protocol and ``docs/adding-a-goal.md`` for a walk-through.
"""

from .bandwidth import Bandwidth as Bandwidth
from .bandwidth import DCGain as DCGain
from .base import BACKOFF as BACKOFF
from .base import Goal as Goal
from .base import Sense as Sense
from .effort import LoadedEffort as LoadedEffort
from .effort import NominalEffort as NominalEffort
from .margins import DelayMargin as DelayMargin
from .margins import GainMargin as GainMargin
from .margins import PhaseMargin as PhaseMargin
from .peaks import PeakDy as PeakDy
from .peaks import PeakNy as PeakNy
from .peaks import PeakRy as PeakRy
from .requirements import REGISTRY as REGISTRY
from .requirements import Requirements as Requirements

__all__ = ["Goal", "Sense", "BACKOFF", "REGISTRY", "Requirements", "PhaseMargin", "DelayMargin", "GainMargin",
           "Bandwidth", "DCGain", "NominalEffort", "LoadedEffort", "PeakRy", "PeakDy", "PeakNy"]
