"""Closed-loop stability under a loop delay as NLP rows (the exact check decides it as well).

Without them a delayed problem whose goals say nothing about the loop's margins (say, only a
peak of ``|H_ny|``) let IPOPT converge to a loop its delay destabilises (campaign seeds 290 and
1224), which the exact check then rejected. The exact check asks the delay-free loop's delay
margin to exceed the delay ``T`` at every gain crossover (:func:`seaopt.loop.metrics.stability`);
the rows ask it at the last one (:meth:`~seaopt.goals.context.RowBuilder.last_gain_crossover`;
``|L|`` is the same with and without the delay), as the margin goals do. Lower crossovers are
left to the exact check.

The delay-free poles get no rows: every in-range design of the bundled plants is stable
without a delay (25 600 random designs and loads), and Hermite-pivot rows at every solve cost
more than they catch (on ``problems/paper.toml`` IPOPT took 19 iterations instead of 6, and
``problems/paper_sensitivity.toml`` ended at a worse local optimum, 0.2596 instead of 0.03096).
An unstable delay-free design is still rejected by the exact check and restarted from.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca

from ..goals.context import RowBuilder
from ..loop.responses_cx import casadi_map

__all__ = ["add_stability_rows"]


def add_stability_rows(b: RowBuilder) -> None:
    """With a loop delay, rows ``stable:delay[i]`` for every scenario (none without one)."""
    if b.spec.delay == 0.0:
        return
    free = casadi_map(dataclasses.replace(b.spec, delay=0.0), "L")
    lwg = b.last_gain_crossover()
    for i in range(b.n_scenarios):
        wg = ca.exp(lwg[i])
        re, im = free(wg, b.Kp, b.Kd, b.wc, b.loads[i], b.d_l)
        # the lag a pure delay may add before the crossover reaches -1, minus the loop's own delay
        b.add(f"stable:delay[{i}]", math.pi + ca.atan2(im, re) - wg * b.spec.delay, 0.0, math.inf)
