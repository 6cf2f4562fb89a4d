"""Files of ``seaopt report`` and ``seaopt mu``, and the CLI's plain-text tables.

:mod:`~seaopt.report.data` holds the data classes the others share and imports none of them;
:mod:`~seaopt.report.build` computes the report and writes it, with the sections of
:mod:`~seaopt.report.sections` (time domain) and :mod:`~seaopt.report.mu`; :mod:`~seaopt.report.markdown`
formats its tables and :mod:`~seaopt.report.text` the terminal's.
"""
