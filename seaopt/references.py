"""Designs and numbers printed in the source report, for comparison only.

formulation.md section 5: with the exact definitions and the 15 dB nominal
effort bound the report's optimum is not feasible; these are kept to be
compared against, never to be asserted as optimal.
"""

from __future__ import annotations

from .loop.controller import Design

__all__ = ["PREVIOUS_DESIGN", "REPORT_DESIGN", "REPORT_KD_AT_KP3", "CENTAURO_I_G"]

#: The previous H-infinity DOB design the report compares against (its ref. [8]).
PREVIOUS_DESIGN = Design(Kp=3.0, Kd=0.019, wc=105.4)

#: The report's optimum (its section IV): PM 55 deg, DM 1.25 ms printed.
REPORT_DESIGN = Design(Kp=10.25, Kd=0.0365, wc=596.34)

#: K_d(3) printed by the report (the exact damping rule gives 0.0197).
REPORT_KD_AT_KP3 = 0.019

#: gear inertia of the CENTAURO medium joint, link-side [kg m^2] (the report's three-body plant)
CENTAURO_I_G = 0.07885
