"""Model error of a tuning problem: plant variants as scenarios, and a parameter box to search.

:class:`Uncertainty` is the ``[uncertainty]`` table of a problem file. Its ``variants`` are plants
the design is tuned and checked against beside the nominal one (every load on every plant, in the
NLP and in the exact check); its ``box`` is searched for the worst plant by
:func:`seaopt.robust.robust_tune`, which adds the worst points it finds to ``variants`` and
re-tunes; ``samples`` and ``seed`` set the Monte-Carlo validation over the box.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ValidationError
from ..loop.model import SEAParams
from ..loop.variants import ParameterBox, PlantVariant
from .budgets import integer_in

__all__ = ["Uncertainty", "MAX_VARIANTS", "MAX_SAMPLES", "MAX_ROUNDS"]

#: plant variants a problem may hold (each one is a copy of every load's rows in the NLP)
MAX_VARIANTS = 24
#: Monte-Carlo samples at most (each is an exact check on every load)
MAX_SAMPLES = 100_000
#: worst-case rounds (re-tunes) at most
MAX_ROUNDS = 20


@dataclass(frozen=True)
class Uncertainty:
    """Plants besides the nominal one.

    Parameters
    ----------
    variants : tuple of PlantVariant
        Scenarios beside the nominal plant (at most :data:`MAX_VARIANTS`), in order.
    box : ParameterBox or None
        Parameter intervals the worst-case search covers (``None``: none).
    samples : int
        Monte-Carlo samples of the validation over ``box``, in [1, :data:`MAX_SAMPLES`].
    seed : int
        Seed of the Monte-Carlo draw, in [0, 2^32).
    rounds : int
        Worst-case rounds at most (tune, search, add the worst points), in [1, :data:`MAX_ROUNDS`].
    """

    variants: tuple[PlantVariant, ...] = ()
    box: ParameterBox | None = None
    samples: int = 1000
    seed: int = 0
    rounds: int = 8

    def __post_init__(self) -> None:
        if isinstance(self.variants, list):
            object.__setattr__(self, "variants", tuple(self.variants))
        if not (isinstance(self.variants, tuple)
                and all(isinstance(v, PlantVariant) for v in self.variants)):
            raise TypeError("`Uncertainty.variants` must be a tuple of PlantVariant")
        if len(self.variants) > MAX_VARIANTS:
            raise ValidationError(f"`uncertainty.variant` must hold at most {MAX_VARIANTS} plants, "
                                  f"got {len(self.variants)}")
        if self.box is not None and not isinstance(self.box, ParameterBox):
            raise TypeError(f"`Uncertainty.box` must be a ParameterBox, got {type(self.box).__name__}")
        integer_in("uncertainty", "samples", self.samples, 1, MAX_SAMPLES)
        integer_in("uncertainty", "seed", self.seed, 0, 2**32 - 1)
        integer_in("uncertainty", "rounds", self.rounds, 1, MAX_ROUNDS)

    def check_plant(self, plant: SEAParams) -> None:
        """The box must be about the problem's own plant (its nominal is what the DOB implements)."""
        if self.box is not None and self.box.nominal != plant:
            raise ValidationError("`uncertainty` box must be built about the problem's `plant`")

    def with_variants(self, added: tuple[PlantVariant, ...]) -> Uncertainty:
        """A copy with ``added`` appended to :attr:`variants`."""
        return Uncertainty(self.variants + added, self.box, self.samples, self.seed, self.rounds)
