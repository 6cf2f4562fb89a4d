"""Plants the controller does not know: perturbed lumped parameters, the three-body gear, boxes of them.

The controller always implements the problem's lumped model ``P_n`` in its DOB and feedforward;
a :class:`PlantVariant` is the plant it actually drives: the lumped model with other parameters,
or the three-body model (gear inertia ``I_g`` split off ``I_m``, coupled by ``k_g`` and ``d_mg``;
:func:`seaopt.loop.model.three_body_actuator`). A :class:`ParameterBox` is a set of variants:
intervals of ``k_b, I_m, d_m, k_g, d_mg`` and optionally ``I_g``. Variants are scenarios of a
tuning problem (``TuningProblem.uncertainty``); :mod:`seaopt.robust.worst_case` searches a box.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ValidationError
from .model import SEAParams, lumped_actuator, three_body_actuator
from .responses import LoopSpec

__all__ = ["PlantVariant", "ParameterBox", "BOX_FIELDS"]

#: plant parameters a box may perturb (``I_g`` besides them makes the plant three-body)
BOX_FIELDS = ("k_b", "I_m", "d_m", "k_g", "d_mg")


@dataclass(frozen=True)
class PlantVariant:
    """The plant a design drives, beside the lumped model its DOB implements.

    Attributes
    ----------
    plant : SEAParams
        Lumped parameters of the plant (the three-body model splits them).
    I_g : float
        Gear inertia [kg m^2] split off ``plant.I_m``; 0: the lumped model itself.
    label : str
        How tables name it.
    """

    plant: SEAParams
    I_g: float = 0.0
    label: str = "variant"

    def __post_init__(self) -> None:
        if not (0.0 <= self.I_g < self.plant.I_m):
            raise ValidationError(f"`I_g` must be in [0, I_m) = [0, {self.plant.I_m:g}) kg m^2 (the gear "
                                  f"inertia is split off the rotor's), got {self.I_g!r}")

    def spec(self, nominal: LoopSpec) -> LoopSpec:
        """``nominal``'s loop (its DOB model, filter and delay) driving this plant."""
        act = (three_body_actuator(self.plant, self.I_g) if self.I_g > 0.0 else lumped_actuator(self.plant))
        return dataclasses.replace(nominal, actuator=act, measured=None)  # a variant is a model


@dataclass(frozen=True)
class ParameterBox:
    """Intervals of plant parameters around a nominal plant (absolute values, SI units).

    Parameters
    ----------
    nominal : SEAParams
        The plant the DOB implements (the box's centre need not be it).
    ranges : mapping of str to (float, float)
        Field of :data:`BOX_FIELDS` -> ``(lo, hi)``.
    I_g : (float, float) or None
        Gear-inertia interval [kg m^2] (three-body variants), or ``None`` for lumped ones.
    """

    nominal: SEAParams
    ranges: Mapping[str, tuple[float, float]]
    I_g: tuple[float, float] | None = None
    names: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        for name, (lo, hi) in self.ranges.items():
            if name not in BOX_FIELDS:
                raise ValidationError(f"a box perturbs {', '.join(BOX_FIELDS)} (and I_g), got {name!r}")
            if not (0.0 < lo <= hi < math.inf):
                raise ValidationError(f"box range of `{name}` must satisfy 0 < lo <= hi, "
                                      f"got [{lo!r}, {hi!r}]")
        if self.I_g is not None and not (0.0 <= self.I_g[0] <= self.I_g[1] < self.nominal.I_m):
            raise ValidationError("box range of `I_g` must satisfy 0 <= lo <= hi < I_m = "
                                  f"{self.nominal.I_m:g} kg m^2, got {list(self.I_g)!r}")
        names = tuple(n for n in BOX_FIELDS if n in self.ranges) + (("I_g",) if self.I_g is not None else ())
        if not names:
            raise ValidationError("a parameter box needs at least one range")
        object.__setattr__(self, "names", names)

    @classmethod
    def relative(cls, nominal: SEAParams, spread: Mapping[str, float],
                 I_g: tuple[float, float] | None = None) -> ParameterBox:
        """``field -> r`` gives ``[(1 - r) x, (1 + r) x]`` around the nominal value ``x`` (``0 <= r < 1``)."""
        for name, r in spread.items():
            if not 0.0 <= r < 1.0:
                raise ValidationError(f"relative spread of `{name}` must be in [0, 1), got {r!r}")
        ranges = {n: ((1.0 - r) * getattr(nominal, n), (1.0 + r) * getattr(nominal, n))
                  for n, r in spread.items()}
        return cls(nominal, ranges, I_g)

    def bounds(self) -> np.ndarray:
        """``(lo, hi)`` per name, shape ``(len(names), 2)``."""
        rows = [self.ranges[n] if n != "I_g" else self.I_g for n in self.names]
        return np.array(rows, dtype=float)

    def variant(self, point: np.ndarray, label: str = "") -> PlantVariant:
        """The plant at ``point`` (values in the order of :attr:`names`)."""
        values = dict(zip(self.names, (float(v) for v in point), strict=True))
        i_g = values.pop("I_g", 0.0)
        plant = dataclasses.replace(self.nominal, **values)
        text = label or ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, point, strict=True))
        return PlantVariant(plant, i_g, text)

    def corners(self) -> np.ndarray:
        """Every corner, shape ``(2^k, k)``."""
        b = self.bounds()
        return np.array([[b[i, j] for i, j in enumerate(bits)]
                         for bits in itertools.product((0, 1), repeat=len(self.names))])

    def centre(self) -> np.ndarray:
        """The box's centre (geometric: the parameters are scales)."""
        b = self.bounds()
        return np.where(b[:, 0] > 0.0, np.sqrt(np.abs(b[:, 0] * b[:, 1])), b.mean(axis=1))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` points drawn uniformly from the box, shape ``(n, k)``."""
        b = self.bounds()
        return b[:, 0] + rng.random((n, len(self.names))) * (b[:, 1] - b[:, 0])
