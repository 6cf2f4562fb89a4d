"""Files of ``seaopt report`` and ``seaopt mu``, and the CLI's plain-text tables.

:mod:`~seaopt.report.data` holds the data classes the others share and imports none of them;
:mod:`~seaopt.report.build` computes the report and writes it, with the sections of
:mod:`~seaopt.report.sections` (time domain) and :mod:`~seaopt.report.mu`; :mod:`~seaopt.report.markdown`
formats its tables and :mod:`~seaopt.report.text` the terminal's. The studies of
:mod:`seaopt.robust` and :mod:`seaopt.timedomain` return data only; their text is written here:
:mod:`~seaopt.report.delay` (the delay study), :mod:`~seaopt.report.mu_tables` (the mu study) and
:mod:`~seaopt.report.dk` (the D-K iteration and study). Imports run one way: this package imports
those, never the reverse.
"""
