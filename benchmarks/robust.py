"""Model error: what robustness to the three-body plant and to a parameter box costs, and buys.

Three parts, in one run:

- ``problems/paper_threebody.toml`` (the three-body plant of the report's gear inertia as a
  scenario beside the lumped loads) against ``problems/paper_robust.toml`` (the same loads, lumped
  only): status, objective and the price in objective, time of a verified design.
- ``problems/paper_uncertain.toml`` through the worst-case loop
  (:func:`seaopt.robust.robust_tune.robust_tune`): rounds, plants per round, wall time of the loop
  and of the Monte-Carlo validation, the fraction of samples meeting every hard goal.
- Every design (the previous H-infinity design, the lumped optimum, the two robust optima) on the
  three-body plant and over the box (:func:`seaopt.robust.model_error.model_error_study`).

Writes ``robust.json`` and ``robust.md`` to ``--out``. Not a timed test.

    python benchmarks/robust.py
    python benchmarks/robust.py --quick     # fewer Monte-Carlo samples (the smoke test)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

from _common import HERE, finished, host, jsonable, machine, md_table

from seaopt import Tuner, load_problem
from seaopt.references import CENTAURO_I_G, PREVIOUS_DESIGN
from seaopt.robust.model_error import model_error_study
from seaopt.robust.robust_tune import robust_tune

ROOT = HERE.parent
PROBLEMS = ROOT / "problems"


def _timed_tune(tuner: Tuner, problem: Any) -> tuple[Any, float]:
    tuner.tune(problem)  # builds the NLP
    t0 = time.perf_counter()
    result = tuner.tune(problem)
    return result, time.perf_counter() - t0


def three_body() -> dict[str, Any]:
    """paper_threebody against the lumped paper_robust."""
    tuner = Tuner()
    lumped, lumped_s = _timed_tune(tuner, load_problem(PROBLEMS / "paper_robust.toml"))
    gear, gear_s = _timed_tune(tuner, load_problem(PROBLEMS / "paper_threebody.toml"))
    def row(r: Any, seconds: float) -> dict[str, Any]:
        return {"status": r.status, "objective": r.objective, "design": r.design.as_dict(), "tune_s": seconds,
                "binding": [b.key for b in r.binding]}

    return {"lumped": row(lumped, lumped_s), "three_body": row(gear, gear_s),
            "price": gear.objective / lumped.objective - 1.0}


def uncertain(samples: int) -> dict[str, Any]:
    """paper_uncertain through the worst-case loop."""
    problem = load_problem(PROBLEMS / "paper_uncertain.toml")
    unc = dataclasses.replace(problem.uncertainty, samples=samples)
    problem = dataclasses.replace(problem, uncertainty=unc)
    t0 = time.perf_counter()
    rr = robust_tune(problem)
    total = time.perf_counter() - t0
    mc = rr.monte_carlo
    return {"status": rr.status, "message": rr.message, "rounds": [
        {"plants": r.plants, "status": r.result.status, "objective": r.result.objective, "seconds": r.seconds,
         "violated": [g.goal for g in r.worst.violated] if r.worst else None} for r in rr.rounds],
        "loop_s": rr.seconds, "total_s": total, "monte_carlo_s": total - rr.seconds,
        "samples": samples, "met": None if mc is None else mc.met,
        "objective": rr.result.objective, "design": rr.result.design.as_dict(),
        "evaluations": None if rr.worst is None else rr.worst.evaluations}


def comparison(samples: int) -> list[dict[str, Any]]:
    """Every design on the three-body plant and over the box."""
    tuner = Tuner()
    paper = load_problem(PROBLEMS / "paper.toml")
    designs = {"previous H-inf": PREVIOUS_DESIGN, "seaopt (lumped)": tuner.tune(paper).design}
    study = model_error_study(paper, designs, CENTAURO_I_G, tuner=tuner, samples=samples)
    return [{"label": r.label, "design": r.design.as_dict(), "objective": r.objective,
             "three_body_pm_deg": r.three_body_pm, "three_body_dm_ms": 1e3 * r.three_body_dm,
             "three_body_ok": r.three_body_ok, "box_worst": r.worst_goal(),
             "monte_carlo": r.monte_carlo.fraction} for r in study.rows]


def markdown(data: dict[str, Any]) -> str:
    tb, unc = data["three_body"], data["uncertain"]
    rounds = md_table(["round", "plants", "status", "objective [s/rad]", "time [s]", "violated in the box"],
                      [[i + 1, r["plants"], r["status"], f"{r['objective']:.4g}", f"{r['seconds']:.1f}",
                        ", ".join(r["violated"] or []) or "none"] for i, r in enumerate(unc["rounds"])])
    rows = md_table(["design", "K_p", "w_c [rad/s]", "objective [s/rad]", "three-body PM [deg]",
                     "three-body DM [ms]", "meets on three-body", "worst goal in the box (normalised)",
                     "Monte-Carlo met"],
                    [[r["label"], f"{r['design']['Kp']:.4g}", f"{r['design']['wc']:.4g}",
                      f"{r['objective']:.4g}",
                      f"{r['three_body_pm_deg']:.1f}", f"{r['three_body_dm_ms']:.3f}",
                      "yes" if r["three_body_ok"] else "no",
                      f"{r['box_worst'][0]} {r['box_worst'][1]:.4f}", f"{100 * r['monte_carlo']:.1f} %"]
                     for r in data["comparison"]])
    m = data["machine"]
    return "\n".join([
        "## Model error: the three-body plant and a parameter box", "",
        f"`problems/paper_threebody.toml`: **{tb['three_body']['status']}**, objective "
        f"{tb['three_body']['objective']:.4g} s/rad against {tb['lumped']['objective']:.4g} for the same "
        f"loads on the lumped model alone (`problems/paper_robust.toml`): robustness to the gear mode costs "
        f"{100 * tb['price']:.0f} % of the objective; a verified design takes "
        f"{tb['three_body']['tune_s']:.2f} s ({tb['lumped']['tune_s']:.2f} s lumped).", "",
        f"`problems/paper_uncertain.toml` (k_b, I_m +-20 %, 3 loads): **{unc['status']}** after "
        f"{len(unc['rounds'])} round(s), {unc['loop_s']:.1f} s for the loop ({unc['evaluations']} exact "
        f"evaluations in the last search) and {unc['monte_carlo_s']:.1f} s for {unc['samples']} Monte-Carlo "
        f"samples, of which {unc['met']} meet every hard goal.", "",
        rounds, "",
        f"Every design on the three-body plant (I_g = {CENTAURO_I_G} kg m^2, the problem's load 0.04 kg m^2) "
        f"and over the box at 3 loads ({data['comparison_samples']} Monte-Carlo samples each):", "",
        rows, "",
        f"Machine: {host(m)}.", ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer Monte-Carlo samples (the smoke test)")
    parser.add_argument("--out", type=Path, default=HERE / "results", help="output directory")
    args = parser.parse_args(argv)
    samples, per_design = (20, 10) if args.quick else (1000, 200)
    started = machine()
    print("paper_threebody against paper_robust ...", file=sys.stderr, flush=True)
    tb = three_body()
    print(f"paper_uncertain: worst-case loop and {samples} Monte-Carlo samples ...", file=sys.stderr,
          flush=True)
    unc = uncertain(samples)
    print("every design on the three-body plant and over the box ...", file=sys.stderr, flush=True)
    comp = comparison(per_design)
    data = jsonable({"machine": finished(started), "three_body": tb, "uncertain": unc, "comparison": comp,
                     "comparison_samples": per_design})
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "robust.json").write_text(json.dumps(data, indent=1) + "\n")
    text = markdown(data)
    (args.out / "robust.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
