"""The movable samples of an NLP's parameter blocks: defaults, starts, and a caller's values checked."""

from __future__ import annotations

import numpy as np

from ..goals.context import Block, StartContext
from ..goals.sampling import Samples

__all__ = ["default_samples", "start_samples", "full_samples"]


def default_samples(parameters: list[Block]) -> Samples:
    """The samples of an unrefined NLP, by name (every parameter block with a default)."""
    return Samples({blk.name: blk.default.copy() for blk in parameters if blk.default is not None})


def start_samples(parameters: list[Block], context: StartContext) -> Samples | None:
    """The samples with a start rule at a start design (``None``: no sample has one)."""
    values = {blk.name: np.asarray(blk.start(context), dtype=float).reshape(blk.default.shape)
              for blk in parameters if blk.default is not None and blk.start is not None}
    return Samples(values) if values else None


def full_samples(parameters: list[Block], samples: Samples | None) -> Samples:
    """``samples`` with the defaults filled in, checked against the blocks' shapes and ranges."""
    default = default_samples(parameters)
    if samples is None:
        return default
    unknown = sorted(set(samples.values) - set(default.values))
    if unknown:
        raise ValueError(f"unknown samples {unknown[0]!r}; this NLP has {sorted(default.values)}")
    uppers = {blk.name: blk.upper for blk in parameters if blk.default is not None}
    out = {}
    for name, base in default.values.items():
        given = samples.get(name)
        value = base if given is None else np.asarray(given, dtype=float)
        if value.shape != base.shape:
            raise ValueError(f"`samples[{name!r}]` must have shape {base.shape}, got {value.shape}")
        if not np.all((value > 0.0) & (value <= uppers[name])):
            raise ValueError(f"`samples[{name!r}]` must lie in (0, {uppers[name]:g}], got {value}")
        out[name] = value
    return Samples(out)
