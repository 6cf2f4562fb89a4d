"""``seaopt measure`` (a simulated bench measurement as CSV) and ``seaopt identify`` (fit the plant).

``seaopt identify DATA... --out DIR`` reads each ``FILE`` (load locked) or ``FILE@I_l`` (a known load
inertia [kg m^2]), fits the lumped model (``--model three_body`` or ``both``: the three-body one too)
and writes ``DIR/identify.json``, ``DIR/bode.png`` and, when a fit determines every parameter,
``DIR/identified.toml``, a problem ready for ``seaopt tune``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

from ..errors import SeaoptError, ValidationError
from ..loop.frf_data import parse_source, read_frf_csv, write_frf_csv
from ..loop.model import TABLE1
from ..problem import load_problem
from .commands import EXIT_FAILED, EXIT_OK, check_writable
from .progress import Progress

__all__ = ["add_identify_parsers", "run_identify", "run_measure", "fix_type", "choose"]

#: a three-body fit is written only when its whitened misfit is below this share of the lumped one's
BETTER = 0.5


def fix_type(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--fix`` (the name is checked against the model by the fit)."""
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or not name or not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"must be NAME=VALUE with a finite number, e.g. k_g=1e4, "
                                         f"got {text!r}")
    return name.strip(), number


def add_identify_parsers(sub: Any, kw: dict[str, Any], number_type: Any, integer_type: Any) -> None:
    """The ``measure`` and ``identify`` subcommands."""
    me = sub.add_parser("measure", help="simulate an open-loop chirp of the problem's actuator, write its "
                        "frequency response as CSV (test data without hardware)", **kw)
    me.add_argument("problem", help="problem file (TOML) whose [plant] is simulated")
    me.add_argument("--out", required=True, metavar="FILE", help="CSV file to write (omega,re,im,std)")
    me.add_argument("--load", type=number_type("--load", 1e-5, 1e5, unit="kg m^2"), default=None,
                    help="known load inertia [kg m^2], in [1e-5, 1e5] (default: locked, simulated as 1e5)")
    me.add_argument("--duration", type=number_type("--duration", 1.0, 1000.0, unit="s"), default=200.0,
                    help="chirp length [s], in [1, 1000] (default 200; 0.1 to 200 Hz, 10 N m)")
    me.add_argument("--coulomb", action="store_true",
                    help="keep the plant's Coulomb friction d_cm (default off)")
    me.add_argument("--three-body", dest="three_body", metavar="I_G", default=None,
                    type=number_type("--three-body", 1e-6, 1e3, unit="kg m^2"),
                    help="simulate the three-body plant with this gear inertia [kg m^2]")
    me.add_argument("--seed", type=integer_type("--seed", 0, 2**32 - 1), default=0, help="noise seed")
    me.add_argument("--quiet", action="store_true", help="no stage lines on stderr")
    idf = sub.add_parser("identify", help="fit the SEA's parameters to measured frequency responses", **kw)
    idf.add_argument("data", nargs="+", metavar="DATA",
                     help="CSV files: FILE (load locked) or FILE@I_l (a known load inertia [kg m^2])")
    idf.add_argument("--out", required=True, metavar="DIR", help="output directory")
    idf.add_argument("--model", choices=("lumped", "three_body", "both"), default="lumped",
                     help="model fitted (both: the three-body one is written if it fits markedly better)")
    idf.add_argument("--fix", type=fix_type, action="append", default=[], metavar="NAME=VALUE",
                     help="hold a parameter at a known value, e.g. --fix k_g=1e4 (repeatable)")
    idf.add_argument("--hold", type=number_type("--hold", 0.0, 0.1, unit="s"), default=0.0,
                     help="sample time [s] of a zero-order hold in the data (sampled measurements), "
                          "in [0, 0.1]")
    idf.add_argument("--delay", type=number_type("--delay", 0.0, 0.1, unit="s"), default=0.0,
                     help="known pure delay in the data [s], in [0, 0.1] (default 0)")
    idf.add_argument("--base", metavar="PROBLEM", default=None,
                     help="problem file: its plant starts the fit, its other tables go to identified.toml")
    idf.add_argument("--sigmas", type=number_type("--sigmas", 0.0, 10.0), default=3.0,
                     help="write the fit's error as an [uncertainty] box of each value +- this many standard "
                          "errors, in [0, 10] (default 3; 0: none), so tune holds for every plant it admits")
    idf.add_argument("--starts", type=integer_type("--starts", 1, 1000), default=24,
                     help="multi-start points, in [1, 1000] (default 24)")
    idf.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    idf.add_argument("--quiet", action="store_true", help="no stage lines on stderr")


def run_measure(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt measure``: one open-loop chirp run and its band-averaged frequency response."""
    import dataclasses

    from ..identify.simulated import chirp_frf, quiet_spec

    problem = load_problem(args.problem)
    out = Path(args.out)
    check_writable(str(out.parent if str(out.parent) else "."))
    spec = quiet_spec(coulomb=args.coulomb)
    if args.three_body is not None:
        if not args.three_body < problem.plant.I_m:
            raise ValidationError(f"--three-body must be below I_m = {problem.plant.I_m:g} kg m^2, "
                                  f"got {args.three_body:g}")
        spec = dataclasses.replace(spec, plant_model="three_body", I_g=args.three_body)
    progress(f"open-loop chirp of {args.duration:g} s on {problem.name}'s plant ...")
    data = chirp_frf(problem.plant, args.load, spec=spec, duration_s=args.duration, seed=args.seed,
                     name=out.name)
    where = "load locked (simulated as 1e5 kg m^2)" if args.load is None else f"load {args.load:g} kg m^2"
    note = (f"simulated by seaopt measure: {problem.name}, {where}, {args.duration:g} s chirp 0.1-200 Hz, "
            f"friction {spec.friction}, plant {spec.plant_model}, seed {args.seed}\n"
            f"sampled at Ts = {spec.Ts:g} s with a zero-order hold: identify with --hold {spec.Ts:g}")
    if args.load is None:
        note += " and FILE@1e5"
    write_frf_csv(data, out, note)
    progress.done(f"wrote {out} ({data.omega.size} frequencies)")
    return EXIT_OK


def choose(fits: dict[str, Any]) -> str | None:
    """The model whose plant is written: the identified one, the three-body only if markedly better."""
    ok = {k: f for k, f in fits.items() if f.status == "identified"}
    if "lumped" in ok and "three_body" in ok:
        return "three_body" if ok["three_body"].scale < BETTER * ok["lumped"].scale else "lumped"
    return next(iter(ok), None)


def run_identify(args: argparse.Namespace, progress: Progress) -> int:
    """``seaopt identify``: fit, print, write identify.json, bode.png and (if determined) identified.toml."""
    from .. import plots
    from ..identify.fit import identify
    from ..identify.problem_text import identified_problem
    from ..report.identify_text import identification_dict, identification_text

    sources = [parse_source(s) for s in args.data]
    data = [read_frf_csv(path, load) for path, load in sources]
    base = load_problem(args.base) if args.base else None
    plant = base.plant if base else TABLE1
    check_writable(args.out)
    models = ("lumped", "three_body") if args.model == "both" else (args.model,)
    fits = {}
    for model in models:
        progress(f"fit the {model} model to {len(data)} measurement(s), {args.starts} starts ...")
        fits[model] = identify(data, plant, model=model, fixed=dict(args.fix), hold_s=args.hold,
                               delay_s=args.delay, starts=args.starts)
    chosen = choose(fits)
    out = Path(args.out)
    written = [out / "identify.json", out / "bode.png"]
    record = json.dumps(identification_dict(fits, chosen), indent=1, allow_nan=False)
    (out / "identify.json").write_text(record)
    plots.save(plots.identification_bode(data, fits), out / "bode.png")
    if chosen is not None:
        loads = sorted({d.I_l for d in data if d.I_l is not None})
        text = identified_problem(fits[chosen], "identified", [s for s, _ in sources],
                                  Path(args.base).read_text(encoding="utf-8") if args.base else None, loads,
                                  args.sigmas)
        path = out / "identified.toml"
        path.write_text(text, encoding="utf-8")
        load_problem(path)  # what is written must load
        written.append(path)
        written += _on_data(fits[chosen], args, sources, out)
    if args.json:
        print(record)
    else:
        print(identification_text(fits, chosen))
    progress.done("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK if chosen is not None else EXIT_FAILED


def _on_data(ident: Any, args: argparse.Namespace, sources: list[tuple[str, float | None]],
             out: Path) -> list[Path]:
    """``on_data.toml``: tuned on the measurements themselves, when they cover the base's loads."""
    from ..identify.problem_text import on_data_problem

    frf = [os.path.relpath(Path(s).resolve(), out.resolve()) + ("" if load is None else f"@{load!r}")
           for s, load in sources]
    base = Path(args.base).read_text(encoding="utf-8") if args.base else None
    path = out / "on_data.toml"
    delay = args.delay + 0.5 * args.hold
    path.write_text(on_data_problem(ident, "on_data", frf, base, delay), encoding="utf-8")
    try:
        load_problem(path)
    except SeaoptError as err:  # e.g. the base's design load was not measured
        path.unlink()
        print(f"seaopt: no on_data.toml (tuning on the data): {err}", file=sys.stderr)
        return []
    return [path]
