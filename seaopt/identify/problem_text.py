"""A tuning problem's TOML with the identified plant: ``seaopt identify``'s ``identified.toml``.

:func:`identified_problem` writes ``name`` and ``[plant]`` from the fit and keeps every other table
of a base problem file verbatim (or writes ``[loads]`` of the measured loads, so the defaults hold
for the rest), and optionally the identification's error as a parameter box. A three-body fit adds
its gear as a plant variant (``[[uncertainty.variant]]``): the
DOB implements the lumped model, and the tuning checks the design on the identified three-body
plant too.
"""

from __future__ import annotations

import re

from ..loop.model import SEAParams
from ..loop.variants import BOX_FIELDS
from .fit import Identification
from .model import RANGES

__all__ = ["identified_problem", "on_data_problem"]

_HEADER = re.compile(r"^\s*\[\[?\s*([\w.-]+)\s*\]\]?\s*(#.*)?$")
_NAME = re.compile(r"^\s*name\s*=")
_UNITS = {"n": "gear ratio [-] (given, not identified)", "k_tau": "torque constant [N m/A] (given)",
          "I_m": "rotor + gear inertia [kg m^2]", "d_m": "rotor + gear viscous friction [N m s/rad]",
          "d_mg": "gear internal damping [N m s/rad]", "d_gl": "torque-sensor internal damping [N m s/rad]",
          "k_g": "gearbox stiffness [N m/rad]", "k_b": "torque-sensor stiffness [N m/rad]",
          "d_cm": "Coulomb friction [N m] (given, simulation only)"}


def _plant_table(plant: SEAParams, ident: Identification) -> list[str]:
    lines = ["[plant]"]
    for name in SEAParams.field_names():
        e = next((x for x in ident.estimates if x.name == name), None)
        how = "" if e is None or e.fixed else f", identified +- {e.std_error:.3g}"
        lines.append(f"{name} = {getattr(plant, name)!r}  # {_UNITS.get(name, name)}{how}")
    return lines


def _without(text: str, tables: tuple[str, ...]) -> list[str]:
    """The lines of ``text`` without the top-level ``name`` and without the ``tables``."""
    out, skipping, top = [], False, True
    for line in text.splitlines():
        header = _HEADER.match(line)
        if header:
            top = False
            skipping = header.group(1).split(".")[0] in tables
        if skipping or (top and (_NAME.match(line) or line.lstrip().startswith("#"))):
            continue  # the base's own name and heading comment describe another problem
        out.append(line)
    return out


def _box(ident: Identification, sigmas: float) -> list[str]:
    """``[uncertainty]`` with ``value +- sigmas`` standard errors of every fitted box field."""
    rows = []
    for e in ident.estimates:
        if e.fixed or e.name not in BOX_FIELDS or not e.std_error > 0.0:
            continue
        lo, hi = RANGES[e.name]
        a, b = max(e.value - sigmas * e.std_error, lo), min(e.value + sigmas * e.std_error, hi)
        rows.append(f"{e.name} = [{a!r}, {b!r}]")
    if not rows:
        return []
    return ["", f"[uncertainty]  # the fit's error: each fitted value +- {sigmas:g} standard errors",
            f"absolute = {{ {', '.join(rows)} }}"]


def identified_problem(ident: Identification, name: str, sources: list[str], base_text: str | None,
                       loads: list[float], sigmas: float = 0.0) -> str:
    """The TOML text of a problem with the plant of ``ident`` (which must be ``"identified"``).

    Parameters
    ----------
    ident : Identification
        The fit.
    name : str
        The new problem's name.
    sources : list of str
        The data files (named in the header comment).
    base_text : str or None
        A problem file whose other tables are kept (its ``[plant]`` and ``name`` replaced; an
        ``[uncertainty]`` table is dropped with a three-body fit, whose gear is then the variant).
    loads : list of float
        The measured load inertias [kg m^2], for ``[loads]`` when there is no base.
    sigmas : float
        With ``sigmas > 0`` an ``[uncertainty]`` box of every fitted value ``+- sigmas`` standard
        errors (a base's ``[uncertainty]`` is then dropped): ``seaopt tune`` then tunes for every
        plant the identification admits (:func:`seaopt.robust.robust_tune.robust_tune`).
    """
    if ident.plant is None:
        raise ValueError(f"no plant to write: the identification is {ident.status}")
    head = [f"# identified by seaopt from {', '.join(sources)} ({ident.model} model; misfit "
            f"{ident.misfit_db:.3g} dB, {ident.misfit_deg:.3g} deg RMS)", f'name = "{name}"', ""]
    body = _plant_table(ident.plant, ident) + [""]
    drop = ("plant", "uncertainty") if ident.model == "three_body" or sigmas > 0.0 else ("plant",)
    if base_text is not None:
        body += _without(base_text, drop)
    else:
        values = ", ".join(repr(v) for v in (loads or [1.0]))
        body += ["[loads]", f"I_l = [{values}]  # load inertias to tune for [kg m^2]: edit", ""]
    body += _box(ident, sigmas) if sigmas > 0.0 else []
    if ident.model == "three_body":
        body += ["", "[[uncertainty.variant]]  # the identified three-body plant, beside the lumped model",
                 'model = "three_body"', f"I_g = {ident.I_g!r}  # gear inertia [kg m^2], identified",
                 'label = "identified three-body"']
    return "\n".join(head + body).rstrip() + "\n"


def _with_delay(lines: list[str], delay_s: float) -> list[str]:
    """``lines`` with ``[controller] loop_delay_s = delay_s`` (replacing any the base gives)."""
    setting = f"loop_delay_s = {delay_s!r}  # the data's delay and half their hold: the loop is sampled alike"
    out, inside, placed = [], False, False
    for line in lines:
        header = _HEADER.match(line)
        if header:
            inside = header.group(1) == "controller"
        if inside and re.match(r"^\s*loop_delay_s\s*=", line):
            continue
        out.append(line)
        if header and inside:
            out.append(setting)
            placed = True
    return out if placed else [*out, "", "[controller]", setting]


def on_data_problem(ident: Identification, name: str, frf: list[str], base_text: str | None,
                    delay_s: float = 0.0) -> str:
    """The TOML text of a problem tuned on the measured responses themselves (``[plant] frf``).

    Parameters
    ----------
    ident : Identification
        The fit (``"identified"``): its lumped plant is the DOB's model and stands for the plant
        where the data cannot (poles, DC values, step responses, ``H_qly``).
    name : str
        The new problem's name.
    frf : list of str
        The measurements as ``plant.frf`` entries (``"FILE"`` or ``"FILE@I_l"``, relative to the
        written file); the loads are theirs.
    base_text : str or None
        A problem file whose other tables are kept (without ``[plant]``, ``[loads]`` and
        ``[uncertainty]``: the data are the scenarios).
    delay_s : float
        The delay [s] the data carry (a known delay plus half a zero-order hold's sample time),
        written as ``[controller] loop_delay_s``: the controller will run sampled as the
        measurement was, and the model then agrees with the data beyond their band and in the
        goals the data cannot show; 0: the base's own.
    """
    if ident.plant is None:
        raise ValueError(f"no plant to write: the identification is {ident.status}")
    head = [f"# tuned on the measured responses {', '.join(frf)}; the DOB implements the {ident.model} fit "
            f"(misfit {ident.misfit_db:.3g} dB, {ident.misfit_deg:.3g} deg RMS)", f'name = "{name}"', ""]
    listed = ", ".join(f'"{f}"' for f in frf)
    body = [*_plant_table(ident.plant, ident), f"frf = [{listed}]  # measured responses: the scenarios", ""]
    rest = _without(base_text, ("plant", "loads", "uncertainty")) if base_text is not None else []
    body += _with_delay(rest, delay_s) if delay_s > 0.0 else rest
    return "\n".join(head + body).rstrip() + "\n"
