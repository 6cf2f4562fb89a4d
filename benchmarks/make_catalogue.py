"""Write the benchmark catalogue: one problem per published actuator, plus seeded random variants.

Usage::

    python benchmarks/make_catalogue.py [--actuators ../shared/data/actuators.toml]
                                        [--out problems/catalogue] [--variants 8] [--seed 1]

Each actuator of the Compliant Joint Toolbox set is lumped as the data file says
(``I_m <- I_m + I_g``, ``d_m <- d_m + d_g``; link-side SI units). The report's
requirements were set for the CENTAURO joint (Table 1); for another actuator they
are scaled by its locked-load natural frequency ``omega_n = sqrt(k_b / I_m)``
relative to Table 1's (139.2 rad/s), so that every problem asks the same of its
own dynamics:

- minimum bandwidth ``40 rad/s * r`` and maximum DOB cut-off ``1500 rad/s * r``,
- minimum delay margin ``1.25 ms / r``,
- phase margin 45 deg and nominal effort 15 dB unchanged (dimensionless),
- load inertias 7 log-spaced over ``[0.04, 10] kg m^2 * I_m / 0.295`` (the report's
  range relative to the rotor), the objective at the smallest.

with ``r = omega_n / 139.2``. The random variants perturb Table 1 (each of
``I_m, d_m, d_mg, k_g, k_b`` by a log-uniform factor in [1/1.5, 1.5]) with a fixed
seed, single load at the scaled worst case.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

TABLE1 = {"n": 80.0, "k_tau": 0.078, "I_m": 0.295, "d_m": 2.22, "d_mg": 80.0, "d_gl": 0.0,
          "k_g": 1.0e4, "k_b": 5714.0}
OMEGA_REF = math.sqrt(TABLE1["k_b"] / TABLE1["I_m"])


def lumped(entry: dict[str, float]) -> dict[str, float]:
    """Table-1-style parameters of a data-file actuator (gear lumped into the rotor)."""
    return {
        "n": float(entry["n"]), "k_tau": float(entry["k_tau"]),
        "I_m": float(entry["I_m"]) + float(entry.get("I_g", 0.0)),
        "d_m": float(entry["d_m"]) + float(entry.get("d_g", 0.0)),
        "d_mg": float(entry["d_mg"]), "d_gl": float(entry.get("d_gl", 0.0)),
        "k_g": float(entry["k_g"]), "k_b": float(entry["k_b"]),
    }


def problem_text(name: str, plant: dict[str, float], loads: str, comment: str) -> str:
    """A problem file for ``plant`` with the report's requirements scaled to it."""
    r = math.sqrt(plant["k_b"] / plant["I_m"]) / OMEGA_REF
    lines = [f"# {comment}", f"# scaling ratio r = omega_n / 139.2 rad/s = {r:.4f}", f'name = "{name}"', "",
             "[plant]"]
    lines += [f"{k} = {v!r}" for k, v in plant.items()]
    lines += ["", "[loads]", loads, "d_l = 0.0", "",
              "[requirements]", "phase_margin_deg = 45.0", f"delay_margin_s = {1.25e-3 / r:.6g}",
              f"bandwidth_min = {40.0 * r:.6g}", "effort_max_db = 15.0", 'effort_map = "nominal"', "",
              "[bounds]", "Kp = [0.0, 20.0]", "Kd = [0.0, 0.2]", f"wc = [0.0, {1500.0 * r:.6g}]", "",
              "[objective]", "weight = 0.5", "",
              "[grid]", f"omega_min = {r:.6g}", f"omega_max = {1e5 * r:.6g}", "points = 200", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    here = Path(__file__).resolve().parent
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--actuators", default=str(here.parent.parent / "shared" / "data" / "actuators.toml"))
    parser.add_argument("--out", default=str(here.parent / "problems" / "catalogue"))
    parser.add_argument("--variants", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = tomllib.loads(Path(args.actuators).read_text())
    for name, entry in data.items():
        plant = lumped(entry)
        scale = plant["I_m"] / TABLE1["I_m"]
        loads = f"I_l_min = {0.04 * scale:.6g}\nI_l_max = {10.0 * scale:.6g}\ncount = 7"
        text = problem_text(name, plant, loads, f"{name} (Compliant Joint Toolbox), lumped gearbox")
        (out / f"{name}.toml").write_text(text)
    rng = np.random.default_rng(args.seed)
    for i in range(args.variants):
        plant = dict(TABLE1)
        for key in ("I_m", "d_m", "d_mg", "k_g", "k_b"):
            plant[key] = float(f"{plant[key] * math.exp(rng.uniform(-math.log(1.5), math.log(1.5))):.6g}")
        loads = f"I_l = [{0.04 * plant['I_m'] / TABLE1['I_m']:.6g}]"
        name = f"random_{args.seed}_{i}"
        (out / f"{name}.toml").write_text(problem_text(name, plant, loads, f"Table 1 perturbed, seed "
                                                                         f"{args.seed}, variant {i}"))
    print(f"wrote {len(data) + args.variants} problems to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
