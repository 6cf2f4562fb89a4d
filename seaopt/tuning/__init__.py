"""The tuning: the CasADi NLP assembled goal by goal, the gridded guess, the exchange step and the tuner.

:mod:`~seaopt.tuning.nlp` (named variables, parameters and rows from the goals),
:mod:`~seaopt.tuning.guess` (the report's Algorithm 1, vectorised), :mod:`~seaopt.tuning.exchange`
(samples moved where the exact check found a gap), :mod:`~seaopt.tuning.solve` (``Tuner``,
``tune``), :mod:`~seaopt.tuning.result` and :mod:`~seaopt.tuning.status` (the verdict and its
vocabulary), :mod:`~seaopt.tuning.nlp_extension` (how another formulation extends the NLP).
"""
