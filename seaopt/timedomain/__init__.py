"""Discrete-time implementation of the torque loop: discretisation, simulation, sampled-loop analysis.

Imports run one way, down this list (no module imports one below it):

- ``tf_fit``, ``reference_controller`` -> ``discrete_controller`` -> ``discretize``: the
  continuous PD + DOB controller and its discrete versions;
- ``sim_budget``: what a simulation costs before it runs (memory and time estimates) and the
  budget it must fit (default 2 GiB and 10 min), which ``simulate`` and ``chirp_runs`` check
  before the first sample, refusing a run or chirp experiment over it with the estimate;
- ``simulation_spec`` -> ``simulation_result`` -> ``signals``; ``sim_plant``, ``sim_friction``,
  ``sim_controller``, ``sim_stepping`` -> ``simulate``: the nonlinear sampled-loop simulator;
- ``sampled_plant`` -> ``exact_loop`` -> ``sampled_metrics``, ``equivalent_delay`` (gathered by
  ``sampled_loop``): the simulated loop as an exact linear discrete-time system;
- ``chirp_runs`` -> ``frf``, ``step_runs`` -> ``model_offsets`` (gathered by ``experiments``):
  the report's simulated experiments; ``delay_study`` on top.

Nothing is imported here: ``seaopt.timedomain.simulate`` stays the module, not the function.
"""
