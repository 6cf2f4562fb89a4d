"""The simulated loop as an exact linear discrete-time system, and its effective delay.

:func:`seaopt.timedomain.simulate.simulate` runs a discrete controller against the continuous plant
through a zero-order hold; with friction, noise and the limiter off that loop is linear and
time-invariant at the sample instants. The pieces that model it exactly, gathered here under
their historical names:

- :func:`discrete_loop`, :class:`DiscreteLoop`, :func:`sampled_delay_margin`
  (:mod:`seaopt.timedomain.exact_loop`) - the discretised controller and the ZOH sampling of the
  continuous plant with the input delay ``n Ts + t_c`` (:mod:`seaopt.timedomain.sampled_plant`,
  the modified z-transform ``x+ = A_d x + b_now a_k + b_prev a_{k-1}``); closed-loop poles,
  stability and the exact delay margin of the sampled-data loop.
- :func:`discrete_metrics`, :class:`DiscreteMetrics` (:mod:`seaopt.timedomain.sampled_metrics`) -
  margins, bandwidth, peaks and effort on the unit circle ``z = e^{j omega Ts}``.
- :func:`effective_delay`, :class:`EffectiveDelay` (:mod:`seaopt.timedomain.equivalent_delay`) -
  the discrete implementation as one delay ``T_eff`` seen by the continuous design (0.192 ms
  derived, 0.203 ms measured for the paper optimum at the default 4 kHz, Tustin).
- :func:`plant_polynomials` (:mod:`seaopt.timedomain.sampled_plant`) - the loaded plant of a
  simulation's plant model.

Times in s, frequencies in rad/s, torques in N m.
"""

from __future__ import annotations

from .equivalent_delay import EffectiveDelay as EffectiveDelay
from .equivalent_delay import effective_delay as effective_delay
from .exact_loop import DiscreteLoop as DiscreteLoop
from .exact_loop import discrete_loop as discrete_loop
from .exact_loop import sampled_delay_margin as sampled_delay_margin
from .sampled_metrics import DiscreteMetrics as DiscreteMetrics
from .sampled_metrics import discrete_metrics as discrete_metrics
from .sampled_plant import plant_polynomials as plant_polynomials

__all__ = [
    "DiscreteLoop", "discrete_loop", "plant_polynomials", "DiscreteMetrics", "discrete_metrics",
    "sampled_delay_margin", "EffectiveDelay", "effective_delay",
]
