"""What a simulation costs before it runs: memory and time estimates, and the budget they must fit.

:func:`seaopt.timedomain.simulate.simulate` and
:func:`seaopt.timedomain.chirp_runs.chirp_experiment` refuse, up front and with the estimate, a
run whose estimate exceeds its :class:`SimulationBudget` (default :data:`DEFAULT_BUDGET`: 2 GiB
and 10 min); ``seaopt simulate`` checks the whole command the same way. Without the check a
``--duration 1e9`` tried to allocate 29 TiB and ``--delay-samples 1000000`` was killed for memory.

The cost model is linear in the two sizes that grow: the samples of a run and its delay line.

- *Arrays.* One run holds, at its peak, the inputs ``(n, 3)``, the outputs ``(n, 7)``, their
  copies in the :class:`~seaopt.timedomain.simulation_result.SimulationResult` and ``t``, ``d``:
  :data:`RUN_PEAK_BYTES` per sample; a finished run keeps :data:`RUN_HELD_BYTES` per sample
  (its nine arrays and the caller's reference).
- *Stepping.* :data:`STEP_S` per sample plus :data:`STEP_S_PER_DELAY` per sample and delay
  sample: the delay line is part of the compiled state and is shifted every sample.
- *Compilation.* Once per loop structure (:class:`~seaopt.timedomain.sim_stepping.UpdateKey`):
  :data:`COMPILE_S` plus :data:`COMPILE_S_PER_DELAY` per delay sample, and
  :data:`COMPILE_BYTES_PER_DELAY` of memory per delay sample (the symbolic update, its
  ``mapaccum`` work vector of ``CHUNK`` states and the compiled code), kept by the cache.
- *Analysis.* The H1 estimate and coherence of a run (``scipy.signal.welch``, twice):
  :data:`ANALYSIS_S` and :data:`ANALYSIS_BYTES` per sample.

Measured on the 2-core development machine while other jobs kept it busy (load average 6-7,
so the times err on the slow side), the report's chirp with noise and Coulomb friction at
4 kHz, maximum resident set size by ``resource.getrusage``:

============================  ========================================================
quantity                      measurement
============================  ========================================================
one run, memory               +111 MiB for 1 M samples, +521 MiB for 4 M (116-137 B)
one run, stepping             0.47-0.61 us per sample without delay line
delay line 1000/2000/3000     8.7/13.9/17.7 us per sample; compile 9.0/19.2/31.3 s;
                              resident +405/+807/+1201 MiB after compiling
``seaopt simulate``, 4 runs   maxrss 257/480/1405 MiB at 50/200/800 s: 388-405 B per
                              chirp sample; 2.0 us (runs) + 2.9 us (steps, FRF) per sample
============================  ========================================================

The constants below round these up; an estimate is a guide (within a factor of about two),
not a promise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ValidationError

__all__ = ["SimulationBudget", "DEFAULT_BUDGET", "SimulationCost", "run_cost", "compile_cost",
           "analysis_cost", "format_duration", "require"]

GIB = 2.0**30
#: bytes per sample of one run at its peak, and of a finished run that is kept
RUN_PEAK_BYTES = 160.0
RUN_HELD_BYTES = 88.0
#: stepping time per sample [s], and its growth per delay-line sample
STEP_S = 0.7e-6
STEP_S_PER_DELAY = 6e-9
#: compilation of one loop structure: time [s], its growth per delay sample, memory per delay sample
COMPILE_S = 1.2
COMPILE_S_PER_DELAY = 0.011
COMPILE_BYTES = 40.0 * 2.0**20
COMPILE_BYTES_PER_DELAY = 0.42 * 2.0**20
#: the FRF estimate and its coherence of one run: time [s] and transient memory per sample
ANALYSIS_S = 0.8e-6
ANALYSIS_BYTES = 64.0


@dataclass(frozen=True)
class SimulationBudget:
    """Largest estimated cost a simulation may have before it is refused.

    Parameters
    ----------
    memory_gib : float
        Memory of the simulation's arrays and compiled code [GiB], > 0 (default 2).
    time_s : float
        Wall time [s], > 0 (default 600, ten minutes).
    """

    memory_gib: float = 2.0
    time_s: float = 600.0

    def __post_init__(self) -> None:
        for name in ("memory_gib", "time_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0.0:
                raise ValidationError(f"`SimulationBudget.{name}` must be > 0 (inf: no limit), got {value!r}")

    def describe(self) -> str:
        """``"2 GiB and 10 min"``."""
        return f"{self.memory_gib:g} GiB and {format_duration(self.time_s)}"


#: the budget simulate, chirp_experiment and ``seaopt simulate`` use unless told otherwise
DEFAULT_BUDGET = SimulationBudget()


@dataclass(frozen=True)
class SimulationCost:
    """Estimated memory [bytes] and wall time [s] of some simulation work; ``+`` adds both.

    Examples
    --------
    >>> cost = run_cost(800_000) + compile_cost(0)
    >>> cost.fits(DEFAULT_BUDGET), cost.describe()
    (True, '0.16 GiB and 1.8 s')
    """

    memory_bytes: float
    time_s: float

    def __add__(self, other: SimulationCost) -> SimulationCost:
        return SimulationCost(self.memory_bytes + other.memory_bytes, self.time_s + other.time_s)

    @property
    def memory_gib(self) -> float:
        """Memory [GiB]."""
        return self.memory_bytes / GIB

    def fits(self, budget: SimulationBudget | None) -> bool:
        """Whether both estimates are within ``budget`` (``None``: no limit)."""
        return budget is None or (self.memory_gib <= budget.memory_gib and self.time_s <= budget.time_s)

    def describe(self) -> str:
        """``"0.3 GiB and 12 s"``: the estimate in the units of the budget."""
        return f"{self.memory_gib:.2g} GiB and {format_duration(self.time_s)}"


def run_cost(n_samples: int, n_delay: int = 0, *, held: bool = False) -> SimulationCost:
    """Arrays and stepping of one run of ``n_samples`` with a delay line of ``n_delay`` samples.

    ``held``: the run is kept after it finished (memory :data:`RUN_HELD_BYTES` per sample),
    else its peak (:data:`RUN_PEAK_BYTES`) is charged. Compilation is not included
    (:func:`compile_cost`).
    """
    per_byte = RUN_HELD_BYTES if held else RUN_PEAK_BYTES
    return SimulationCost(per_byte * n_samples, n_samples * (STEP_S + STEP_S_PER_DELAY * n_delay))


def compile_cost(n_delay: int) -> SimulationCost:
    """Compiling one loop structure with a delay line of ``n_delay`` samples (kept by the cache)."""
    return SimulationCost(COMPILE_BYTES + COMPILE_BYTES_PER_DELAY * n_delay,
                          COMPILE_S + COMPILE_S_PER_DELAY * n_delay)


def analysis_cost(n_samples: int, runs: int = 1) -> SimulationCost:
    """The FRF estimate and coherence of ``runs`` runs of ``n_samples`` each, one after the other."""
    return SimulationCost(ANALYSIS_BYTES * n_samples, runs * ANALYSIS_S * n_samples)


def format_duration(seconds: float) -> str:
    """A wall time for people: ``"0.4 s"``, ``"12 s"``, ``"4.5 min"``, ``"3.2 h"``, ``"27 d"``.

    Examples
    --------
    >>> [format_duration(s) for s in (0.42, 12.3, 600.0, 11520.0, 2.3e6, math.inf)]
    ['0.42 s', '12 s', '10 min', '3.2 h', '27 d', 'unlimited']
    """
    if not math.isfinite(seconds):
        return "unlimited"
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.2g} {unit}"
    return f"{seconds:.2g} s"


def require(cost: SimulationCost, budget: SimulationBudget | None, what: str, hint: str) -> None:
    """Refuse ``what`` (a phrase such as ``"a run of 800000 samples"``) if ``cost`` exceeds ``budget``.

    Raises
    ------
    ValidationError
        ``"<what> needs an estimated <memory> GiB and <time>, over the budget of ...; <hint>"``.
    """
    if budget is not None and not cost.fits(budget):
        raise ValidationError(f"{what} needs an estimated {cost.describe()}, over the budget of "
                              f"{budget.describe()}; {hint}")
