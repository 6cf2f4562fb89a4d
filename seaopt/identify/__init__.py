"""From the bench: measured frequency responses, and the SEA's parameters fitted to them.

- :mod:`seaopt.loop.frf_data` (physics layer, beside the measured plant a problem can be tuned on) -
  :class:`FRFData` and its CSV format (read, write, python-control);
- :mod:`~seaopt.identify.model` - the plant responses the fit evaluates, symbolic in the parameters;
- :mod:`~seaopt.identify.fit` - :func:`identify`: weighted nonlinear least squares in CasADi/IPOPT,
  multi-start, standard errors and the directions the data cannot see;
- :mod:`~seaopt.identify.simulated` - chirp data of the simulated actuator (tests without hardware).

The modules return data; the CLI (``seaopt identify``) writes it, :mod:`seaopt.plots` draws it.
"""
