"""Simulated experiments of the report's section VI: chirp runs, FRF estimates, step responses.

The experiments live in one module per job; this module gathers them under their historical names:

- :mod:`seaopt.timedomain.chirp_runs` - :func:`comparison_designs` (the four controllers of the
  report's Fig. 14: the seaopt optimum, the previous design, PD only and "ideal"),
  :func:`chirp_experiment` (the report's chirp, linear 0.1 -> 200 Hz, 10 N m, for each),
  :func:`smallest_load`, :func:`ideal_spec`, :func:`linear_spec` and :func:`window`;
- :mod:`seaopt.timedomain.frf` - :func:`frf_estimate`, :func:`frf_coherence` (the H1 estimate
  ``S_ry / S_rr`` of a run, Welch averages, Hann window, and its coherence, restricted to the chirp
  band) and :func:`frf_error`;
- :mod:`seaopt.timedomain.step_runs` - :func:`step_experiment`: reference-step and
  input-disturbance-step metrics;
- :mod:`seaopt.timedomain.model_offsets` - :func:`hold_delay_from_simulation` (the hold and
  input delay measured on an open-loop run) and :func:`frf_offset` (a linear noise-free
  chirp's H1 estimate beside the models that explain its ~1.4 dB offset at 80-200 Hz).

Frequencies of signals in Hz, of responses in rad/s; times in s, torques in N m.
"""

from __future__ import annotations

from .chirp_runs import Variant as Variant
from .chirp_runs import chirp_experiment as chirp_experiment
from .chirp_runs import comparison_designs as comparison_designs
from .chirp_runs import ideal_spec as ideal_spec
from .chirp_runs import linear_spec as linear_spec
from .chirp_runs import smallest_load as smallest_load
from .chirp_runs import window as window
from .frf import frf_coherence as frf_coherence
from .frf import frf_error as frf_error
from .frf import frf_estimate as frf_estimate
from .model_offsets import OFFSET_BANDS_HZ as OFFSET_BANDS_HZ
from .model_offsets import FrfOffset as FrfOffset
from .model_offsets import frf_offset as frf_offset
from .model_offsets import hold_delay_from_simulation as hold_delay_from_simulation
from .signals import CHIRP_AMPLITUDE as CHIRP_AMPLITUDE
from .signals import CHIRP_BAND_HZ as CHIRP_BAND_HZ
from .signals import disturbance_metrics as disturbance_metrics
from .step_runs import StepExperiment as StepExperiment
from .step_runs import step_experiment as step_experiment

__all__ = [
    "Variant", "comparison_designs", "ideal_spec", "linear_spec", "smallest_load", "chirp_experiment",
    "frf_estimate", "frf_coherence", "frf_error", "StepExperiment", "step_experiment", "disturbance_metrics",
    "CHIRP_BAND_HZ", "window", "hold_delay_from_simulation", "OFFSET_BANDS_HZ", "FrfOffset", "frf_offset",
]
