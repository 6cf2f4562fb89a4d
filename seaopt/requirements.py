"""Design requirements (formulation.md sections 4-5).

A requirement set is data: levels a design must meet. :mod:`seaopt.evaluate`
checks them with the exact metrics; the tuning problem turns them into smooth
sampled inequalities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .errors import ValidationError
from .loop.model import check_nonnegative

__all__ = ["Requirements", "EffortMap"]

EffortMap = Literal["nominal", "loaded"]


@dataclass(frozen=True, kw_only=True)
class Requirements:
    """Levels every scenario must meet; ``None`` switches a requirement off.

    Parameters
    ----------
    phase_margin_deg : float or None
        Minimum phase margin over all gain crossovers [deg], in [0, 180].
    delay_margin_s : float or None
        Minimum delay margin [s], >= 0.
    bandwidth_min : float or None
        Minimum closed-loop bandwidth of ``H_ry`` [rad/s], >= 0.
    effort_max_db : float or None
        Maximum H-infinity norm of the effort map [dB].
    effort_map : {"nominal", "loaded"}
        Which effort map the bound applies to: ``H_ru`` of the nominal loop
        (default; the report's intent) or of the loaded loop (unbounded for a
        free load, so such a bound is infeasible unless ``d_l > 0``).
    gain_margin_db : float or None
        Minimum gain margin [dB], >= 0 (infinite when there is no phase crossover).
    peak_ry_max_db, peak_dy_max_db, peak_ny_max_db : float or None
        Maximum peaks of ``|H_ry|``, ``|H_dy|``, ``|H_ny|`` over frequency [dB].
    """

    phase_margin_deg: float | None = 45.0
    delay_margin_s: float | None = 1.25e-3
    bandwidth_min: float | None = 40.0
    effort_max_db: float | None = 15.0
    effort_map: EffortMap = "nominal"
    gain_margin_db: float | None = None
    peak_ry_max_db: float | None = None
    peak_dy_max_db: float | None = None
    peak_ny_max_db: float | None = None

    def __post_init__(self) -> None:
        if self.phase_margin_deg is not None:
            check_nonnegative("requirements", "phase_margin_deg", self.phase_margin_deg, "deg")
            if self.phase_margin_deg > 180.0:
                raise ValidationError(
                    "`requirements.phase_margin_deg` must be in [0, 180] deg, "
                    f"got {self.phase_margin_deg!r}"
                )
        if self.delay_margin_s is not None:
            check_nonnegative("requirements", "delay_margin_s", self.delay_margin_s, "s")
        if self.bandwidth_min is not None:
            check_nonnegative("requirements", "bandwidth_min", self.bandwidth_min, "rad/s")
        if self.gain_margin_db is not None:
            check_nonnegative("requirements", "gain_margin_db", self.gain_margin_db, "dB")
        for name in ("effort_max_db", "peak_ry_max_db", "peak_dy_max_db", "peak_ny_max_db"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not math.isfinite(value)):
                raise ValidationError(f"`requirements.{name}` must be a finite number of dB, got {value!r}")
        if self.effort_map not in ("nominal", "loaded"):
            raise ValidationError(
                f"`requirements.effort_map` must be 'nominal' or 'loaded', got {self.effort_map!r}"
            )

    def active(self) -> dict[str, float]:
        """The switched-on requirements, name -> level."""
        names = (
            "phase_margin_deg", "delay_margin_s", "bandwidth_min", "effort_max_db",
            "gain_margin_db", "peak_ry_max_db", "peak_dy_max_db", "peak_ny_max_db",
        )
        return {n: getattr(self, n) for n in names if getattr(self, n) is not None}
