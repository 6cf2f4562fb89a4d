"""The physics of the torque loop and its exact metrics.

:mod:`~seaopt.loop.model` (SEA parameters, lumped and three-body actuators, loads),
:mod:`~seaopt.loop.controller` (Q filter, design), :mod:`~seaopt.loop.responses` (every
closed-loop map written once, evaluated by numpy, CasADi and as DC limits),
:mod:`~seaopt.loop.systems` (the independent python-control block diagram),
:mod:`~seaopt.loop.metrics` (root-found crossings, refined peaks, stability from poles),
:mod:`~seaopt.loop.damping` (the damping rule and its fit), :mod:`~seaopt.loop.sampled`
(shared rules on sampled responses and pole sets). Nothing here knows of requirements.
"""
