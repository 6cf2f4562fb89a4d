"""Robust control of the SEA: H-infinity DOB baseline, uncertainty, mu-analysis and mu-synthesis.

- problem and exact evaluation: :mod:`~seaopt.robust.mixed_sensitivity` (the DOB's mixed-sensitivity
  weights and peak), :mod:`~seaopt.robust.uncertainty` (the load range as LFT and as cover),
  :mod:`~seaopt.robust.interconnection` (the robust-performance ``M``), :mod:`~seaopt.robust.mu`
  (mu bounds), :mod:`~seaopt.robust.norms` (peaks, verified H-infinity norms, frequency scaling);
- the H-infinity DOB design: :mod:`~seaopt.robust.hinf` (both routes, compared), route (a)
  :mod:`~seaopt.robust.hinf_nlp`, route (b) :mod:`~seaopt.robust.hinf_control`, and the full-order
  synthesis :mod:`~seaopt.robust.hinf_synthesis`;
- mu-analysis: :mod:`~seaopt.robust.mu_analysis` (one PD + DOB design), :mod:`~seaopt.robust.mu_lti`
  (any LTI controller), :mod:`~seaopt.robust.mu_nlp` (mu in the tuning NLP),
  :mod:`~seaopt.robust.mu_study` (the study over several designs);
- mu-synthesis: :mod:`~seaopt.robust.dk` (D-K iteration), :mod:`~seaopt.robust.dk_scaling` (its D step),
  :mod:`~seaopt.robust.dk_plant` (the SEA's problem), :mod:`~seaopt.robust.dk_study` (design and checks);
- model error: :mod:`~seaopt.robust.variants` (exact checks on plants the DOB does not know,
  :mod:`seaopt.loop.variants`), :mod:`~seaopt.robust.worst_case` (the worst point of a box per
  goal, Monte-Carlo validation), :mod:`~seaopt.robust.robust_tune` (tune, search the box, add the
  worst points, re-tune) and :mod:`~seaopt.robust.model_error` (designs on the three-body plant and
  over a box, for the report).

The modules return data; figures of it are in :mod:`seaopt.plots`, which this package never imports.
"""
