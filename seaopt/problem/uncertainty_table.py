"""A problem file's ``[uncertainty]`` table to an :class:`~seaopt.problem.uncertainty.Uncertainty`.

::

    [uncertainty]
    relative = { k_b = 0.2, I_m = 0.2 }  # box: [(1 - r) x, (1 + r) x] about the plant's x, 0 <= r < 1
    absolute = { d_m = [1.8, 2.6] }      # box: [lo, hi] in SI units, 0 < lo <= hi
    I_g = [0.0, 0.08]                    # box over the gear inertia [kg m^2], 0 <= lo <= hi < I_m
    samples = 1000                       # Monte-Carlo samples over the box (default 1000)
    seed = 0                             # Monte-Carlo seed (default 0)
    rounds = 8                           # worst-case rounds at most (default 8)

    [[uncertainty.variant]]              # a fixed plant beside the nominal one (0 ... MAX_VARIANTS)
    model = "three_body"                 # "lumped" (default) or "three_body"
    I_g = 0.07885                        # gear inertia [kg m^2]: three_body only (required), in (0, I_m)
    k_b = 5000.0                         # overrides of k_b, I_m, d_m, k_g, d_mg, d_gl (optional)
    label = "three-body, report's I_g"   # optional, distinct (default "three-body I_g = 0.07885, ...")

A box field (:data:`~seaopt.loop.variants.BOX_FIELDS`) is relative or absolute, not both; the box's
ends lie in the plant's ranges (docs/ranges.md), ``I_g`` below its smallest ``I_m``; labels differ.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import ProblemFileError, ValidationError
from ..loop.model import PLANT_RANGES, SEAParams, short
from ..loop.variants import BOX_FIELDS, ParameterBox, PlantVariant
from .budgets import INTEGERS, shown
from .uncertainty import MAX_ROUNDS, MAX_SAMPLES, MAX_VARIANTS, Uncertainty

__all__ = ["uncertainty_from_table", "uncertainty_range", "OVERRIDES"]

#: plant fields a ``[[uncertainty.variant]]`` may override
OVERRIDES = ("k_b", "I_m", "d_m", "k_g", "d_mg", "d_gl")
_KEYS = {"relative", "absolute", "I_g", "samples", "seed", "rounds", "variant"}
_VARIANT_KEYS = {"model", "I_g", "label", *OVERRIDES}
_BOX = f"a table of fields {', '.join(BOX_FIELDS[:-1])} or {BOX_FIELDS[-1]}"
_RANGES = {"relative": f"{_BOX}, each r in [0, 1)", "relative.field": "in [0, 1)",
           "absolute": f"{_BOX}, each [lo, hi]", "I_g": "[lo, hi] with 0 <= lo <= hi < I_m kg m^2",
           "samples": f"an integer in [1, {MAX_SAMPLES}]", "seed": f"an integer in [0, {2**32 - 1}]",
           "rounds": f"an integer in [1, {MAX_ROUNDS}]", "variant.I_g": "in (0, I_m) kg m^2",
           "variant": f"an array of at most {MAX_VARIANTS} tables [[uncertainty.variant]]"}


def uncertainty_range(key: str) -> str:
    """What ``uncertainty.<key>`` allows (``"relative.k_b"``: ``"in [0, 1)"``), "" if unknown."""
    head, _, name = key.partition(".")
    if head == "absolute" and name in BOX_FIELDS:
        return f"[lo, hi] with 0 < lo <= hi, each {PLANT_RANGES[name]}"
    if head == "variant" and name in OVERRIDES:
        return str(PLANT_RANGES[name])
    return _RANGES.get("relative.field" if head == "relative" and name in BOX_FIELDS else key, "")


def _keys(table: Any, where: str, allowed: set[str] | tuple[str, ...], what: str) -> dict[Any, Any]:
    """``table`` as a dict with keys from ``allowed``, else a :class:`ProblemFileError` naming ``where``."""
    if not isinstance(table, Mapping):
        raise ProblemFileError(f"`{where}` must be {what}, got {shown(table)}")
    if unknown := sorted(set(table) - set(allowed), key=str):  # key=str: a dict from code may have others
        raise ProblemFileError(f"unknown key `{where}.{unknown[0]}`; allowed keys in {where}: "
                               f"{', '.join(sorted(allowed))}")
    return dict(table)


def _float(where: str, value: Any, allowed: str) -> float:
    """``value`` as a float (a bool, a string or an integer beyond a float's range refused)."""
    if isinstance(value, bool) or not isinstance(value, (*INTEGERS, float, np.floating)):
        raise ProblemFileError(f"`{where}` must be a number ({allowed}), got {shown(value)}")
    try:
        return float(value)
    except OverflowError:  # a TOML integer has no size limit
        raise ValidationError(f"`{where}` must be {allowed}, got {shown(value)}") from None


def _pair(where: str, value: Any, allowed: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ProblemFileError(f"`{where}` must be a list [lo, hi] ({allowed}), got {shown(value)}")
    return _float(where, value[0], allowed), _float(where, value[1], allowed)


def _box(t: dict[str, Any], plant: SEAParams) -> ParameterBox | None:
    """The box of ``relative``, ``absolute`` and ``I_g`` (``None`` if none of them is given)."""
    if not {"relative", "absolute", "I_g"} & set(t):
        return None
    rel = _keys(t.get("relative", {}), "uncertainty.relative", BOX_FIELDS, _RANGES["relative"])
    ab = _keys(t.get("absolute", {}), "uncertainty.absolute", BOX_FIELDS, _RANGES["absolute"])
    if both := sorted(set(rel) & set(ab), key=BOX_FIELDS.index):
        raise ProblemFileError(f"`uncertainty.relative.{both[0]}` and `uncertainty.absolute.{both[0]}`: "
                               "give a field's range either relative or absolute, not both")
    ranges: dict[str, tuple[float, float]] = {}
    for name, value in rel.items():
        where, x = f"uncertainty.relative.{name}", getattr(plant, name)
        r = _float(where, value, "in [0, 1)")
        if not 0.0 <= r < 1.0:
            raise ValidationError(f"`{where}` must be in [0, 1), got {shown(value)}")
        if x == 0.0:
            raise ValidationError(f"`{where}`: the plant's {name} is 0; give `uncertainty.absolute.{name}`")
        ranges[name] = ((1.0 - r) * x, (1.0 + r) * x)  # as ParameterBox.relative makes them
    for name, value in ab.items():
        where, allowed = f"uncertainty.absolute.{name}", uncertainty_range(f"absolute.{name}")
        ranges[name] = lo, hi = _pair(where, value, allowed)
        if not 0.0 < lo <= hi < math.inf:
            raise ValidationError(f"`{where}` must be {allowed}, got {shown(value)}")
    for name, (lo, hi) in ranges.items():  # every point of the box must be a plant
        if not (PLANT_RANGES[name].contains(lo) and PLANT_RANGES[name].contains(hi)):
            where = f"uncertainty.{'relative' if name in rel else 'absolute'}.{name}"
            raise ValidationError(f"`{where}` must keep the box {PLANT_RANGES[name]}, got [{lo:g}, {hi:g}]")
    i_g: tuple[float, float] | None = None
    if "I_g" in t:
        i_m = ranges.get("I_m", (plant.I_m, plant.I_m))[0]
        allowed = f"[lo, hi] with 0 <= lo <= hi < I_m = {short(i_m)} kg m^2" + (
            " (the box's smallest I_m)" if "I_m" in ranges else "")
        i_g = _pair("uncertainty.I_g", t["I_g"], allowed)
        if not 0.0 <= i_g[0] <= i_g[1] < i_m:
            raise ValidationError(f"`uncertainty.I_g` must be {allowed}, got {shown(t['I_g'])}")
    if not ranges and i_g is None:
        raise ValidationError("`uncertainty.relative` / `absolute` / `I_g`: a box needs a range, got none")
    return ParameterBox(plant, ranges, i_g)


def _variant(i: int, value: Any, plant: SEAParams) -> PlantVariant:
    """The ``i``-th ``[[uncertainty.variant]]``."""
    where = f"uncertainty.variant[{i}]"
    t = _keys(value, where, _VARIANT_KEYS, "a table of model, I_g, label or plant overrides")
    model = t.get("model", "lumped")
    if model not in ("lumped", "three_body"):
        error = ValidationError if isinstance(model, str) else ProblemFileError
        raise error(f"`{where}.model` must be 'lumped' or 'three_body', got {shown(model)}")
    overrides = {k: _float(f"{where}.{k}", t[k], str(PLANT_RANGES[k])) for k in OVERRIDES if k in t}
    try:
        varied = dataclasses.replace(plant, **overrides)
    except ValidationError as err:  # SEAParams names `plant.<field>`
        raise ValidationError(str(err).replace("`plant.", f"`{where}.", 1)) from None
    i_g, allowed = 0.0, f"in (0, I_m) = (0, {short(varied.I_m)}) kg m^2"
    if ("I_g" in t) != (model == "three_body"):  # only a three-body plant has a separate gear inertia
        raise ProblemFileError(f"`{where}.I_g` is required with model = 'three_body' (gear inertia {allowed})"
                               if model == "three_body" else f"`{where}.I_g` is only for model = "
                               "'three_body' (a lumped plant has no separate gear inertia)")
    if model == "three_body":
        i_g = _float(f"{where}.I_g", t["I_g"], allowed)
        if not 0.0 < i_g < varied.I_m:
            raise ValidationError(f"`{where}.I_g` must be {allowed}, got {shown(t['I_g'])}")
    elif varied == plant:
        raise ValidationError(f"`{where}` must differ from the nominal plant (override one of its fields)")
    parts = ([f"three-body I_g = {i_g:g}"] if i_g else []) + [f"{k} = {v:g}" for k, v in overrides.items()]
    label = t.get("label", ", ".join(parts))
    if not isinstance(label, str) or not label.strip() or "\n" in label or "\r" in label:
        error = ValidationError if isinstance(label, str) else ProblemFileError
        raise error(f"`{where}.label` must be a non-empty one-line string, got {shown(label)}")
    return PlantVariant(varied, i_g, label)


def uncertainty_from_table(table: Mapping[str, Any], plant: SEAParams) -> Uncertainty:
    """The :class:`Uncertainty` of a problem file's ``[uncertainty]`` table (format above).

    Parameters
    ----------
    table : mapping
        The table as :func:`tomllib.loads` returns it; ``{}`` gives ``Uncertainty()``.
    plant : SEAParams
        The problem's plant: the box lies about it, the variants override it.

    Raises
    ------
    ProblemFileError
        On an unknown key, a wrong type, a field both relative and absolute, a misplaced ``I_g``.
    ValidationError
        On a value out of range, a variant like the nominal or another one, a repeated label.
    """
    t = _keys(table, "uncertainty", _KEYS, "a table [uncertainty]")
    given = t.get("variant", [])
    if not isinstance(given, list):
        raise ProblemFileError(f"`uncertainty.variant` must be {_RANGES['variant']}, got {shown(given)}")
    if len(given) > MAX_VARIANTS:  # each is a copy of every load's rows in the NLP
        raise ValidationError(f"`uncertainty.variant` must hold at most {MAX_VARIANTS} plants, got "
                              f"{len(given)}")
    variants: list[PlantVariant] = []
    for i, value in enumerate(given):
        v = _variant(i, value, plant)
        for j, other in enumerate(variants):
            if v.label == other.label:
                raise ValidationError(f"`uncertainty.variant[{i}].label` must differ from the labels of the "
                                      f"other variants, got {shown(v.label)} (as variant[{j}])")
            if (v.plant, v.I_g) == (other.plant, other.I_g):  # the NLP would carry the same plant twice
                raise ValidationError(f"`uncertainty.variant[{i}]` must differ from the other variants, got "
                                      f"the plant of variant[{j}] again")
        variants.append(v)
    counts: dict[str, Any] = {k: t[k] for k in ("samples", "seed", "rounds") if k in t}
    for key, value in counts.items():  # a wrong type here; the ranges are Uncertainty's checks
        if isinstance(value, bool) or not isinstance(value, INTEGERS):
            raise ProblemFileError(f"`uncertainty.{key}` must be {_RANGES[key]}, got {shown(value)}")
    return Uncertainty(tuple(variants), _box(t, plant), **counts)
