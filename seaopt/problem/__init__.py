"""Tuning problems as data: the frozen :class:`TuningProblem` and its TOML file format.

A problem file has one plain ``key = value`` line per parameter, in these
tables (every key optional unless marked; unknown tables or keys are errors):

``name``
    Problem name (top level, string).
``[plant]``
    The :class:`~seaopt.loop.model.SEAParams` fields ``n, k_tau, I_m, d_m, d_mg, d_gl,
    k_g, k_b`` (all required) and ``d_cm``.
``[loads]``
    Either ``I_l = [..]`` (list of different inertias) or ``I_l_min``, ``I_l_max``, ``count``
    (log-spaced); ``d_l`` load viscous friction for all of them (default 0).
``[controller]``
    ``filter`` ("butterworth" | "binomial" | "none"), ``filter_order``, ``damping_ratio``
    (0.875), ``damping_fit_degree`` (8), ``loop_delay_s`` (loop delay ``T`` [s], 0: the
    plant sees the command delayed, ``P e^{-sT}``; margins then apply on top of it).
``[requirements]``
    one key per goal of :data:`seaopt.goals.REGISTRY` (a key left out takes its
    default level, ``false`` switches it off) and ``effort_map``.
``[bounds]``
    ``Kp = [lo, hi]``, ``Kd = [lo, hi]`` [s], ``wc = [lo, hi]`` [rad/s].
``[objective]``
    ``weight`` (w of report eq. 14, in [0, 1]) and ``design_load`` (the load
    inertia the objective is evaluated at, one of the loads; default the smallest).
``[grid]``
    ``omega_min``, ``omega_max`` [rad/s] and ``points`` of the optimiser's grid.
``[uncertainty]``
    Model error (:class:`Uncertainty`, format in :mod:`seaopt.problem.uncertainty_table`): a box
    of plant parameters, ``relative = {k_b = 0.2, ...}`` (``[(1 - r) x, (1 + r) x]`` about the
    plant's value, ``0 <= r < 1``), ``absolute = {d_m = [lo, hi], ...}`` (of ``k_b, I_m, d_m,
    k_g, d_mg``) and ``I_g = [lo, hi]`` (gear inertia, three-body plants), searched for the worst
    case (``rounds``, default 8) and sampled (``samples``, 1000, ``seed``, 0); and
    ``[[uncertainty.variant]]`` tables (at most :data:`~seaopt.problem.uncertainty.MAX_VARIANTS`),
    fixed plants tuned and checked beside the nominal one: ``model`` ("lumped" | "three_body",
    with ``I_g``), overrides of ``k_b, I_m, d_m, k_g, d_mg, d_gl`` and a ``label``. Without the
    table: ``Uncertainty()``.

Every number has a range (docs/ranges.md; the plant's in
:data:`~seaopt.loop.model.PLANT_RANGES`, the tunables' in
:data:`~seaopt.loop.controller.DESIGN_RANGES`) and every size a budget
(:data:`MAX_LOADS`, :data:`MAX_GRID_POINTS`, :data:`MAX_LOAD_POINTS` counting every load on every
plant, :data:`MAX_FILE_BYTES`).
An error is one line naming the field (and, from a file, the file and line) and what is allowed.

The parts: :mod:`seaopt.problem.budgets` (sizes, ranges and the NLP's cost model),
:mod:`seaopt.problem.tuning_problem` (the dataclasses), :mod:`seaopt.problem.uncertainty` (the model
error), :mod:`seaopt.problem.tables` and :mod:`seaopt.problem.uncertainty_table` (the tables to a
problem) and :mod:`seaopt.problem.file` (reading the file); their public names are re-exported here.
"""

from __future__ import annotations

from .budgets import (
    DAMPING_RATIO,
    DESIGN_LOAD_RTOL,
    GRID_OMEGA,
    LOOP_DELAY,
    MAX_FILE_BYTES,
    MAX_GRID_POINTS,
    MAX_LOAD_POINTS,
    MAX_LOADS,
    REFINEMENT,
    WEIGHT,
    estimate_text,
    nlp_build_estimate,
)
from .file import load_problem
from .tables import problem_from_dict
from .tuning_problem import Bounds, Grid, Objective, TuningProblem
from .uncertainty import Uncertainty

__all__ = [
    "Bounds",
    "Objective",
    "Grid",
    "TuningProblem",
    "Uncertainty",
    "load_problem",
    "problem_from_dict",
    "nlp_build_estimate",
    "estimate_text",
    "MAX_LOADS",
    "MAX_GRID_POINTS",
    "MAX_LOAD_POINTS",
    "REFINEMENT",
    "MAX_FILE_BYTES",
    "GRID_OMEGA",
    "LOOP_DELAY",
    "DESIGN_LOAD_RTOL",
    "WEIGHT",
    "DAMPING_RATIO",
]
