"""Random invalid problem files and command lines: one line naming the field and its range, exit 2.

A property-based campaign (issue 13): the bundled problem files mutated at random (a wrong type, a
non-finite, negative, huge or out-of-range number, an empty list, an unknown key or table, a
required key deleted, a duplicated table or key, garbage bytes, a byte-order mark, UTF-16, a
truncation) and random command lines (bad numbers for every numeric option, unknown options and
choices, missing values, a missing file, a directory, a device, an unwritable output directory).
Every refusal is exit status 2 with one line on stderr naming the field or option (and, for a
number out of range, its allowed range), nothing on stdout and never a traceback. No refused input
may start any work: the solver, the simulator and the report writers are replaced by tripwires.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from seaopt.cli import main
from seaopt.errors import SeaoptError
from seaopt.goals import REGISTRY
from seaopt.loop.model import SEAParams
from seaopt.problem import load_problem

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).parent.parent
PAPER = ROOT / "problems" / "paper.toml"
BASES = sorted((ROOT / "problems").rglob("*.toml"))
TEXTS = {p.name: p.read_text(encoding="utf-8") for p in BASES}
DATA = {name: tomllib.loads(text) for name, text in TEXTS.items()}
SETTINGS = settings(derandomize=True, database=None, deadline=None, max_examples=800,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

#: every key of every table a problem file may have (the optional ones too)
KEYS: dict[str, list[str]] = {
    "plant": list(SEAParams.field_names()),
    "loads": ["I_l", "I_l_min", "I_l_max", "count", "d_l"],
    "controller": ["filter", "filter_order", "damping_ratio", "damping_fit_degree", "loop_delay_s"],
    "requirements": sorted({g.key for g in REGISTRY} | {"effort_map"}),
    "bounds": ["Kp", "Kd", "wc"],
    "objective": ["weight", "design_load"],
    "grid": ["omega_min", "omega_max", "points"],
}
#: a refusal of a mutated field may name the field it is compared with instead
RELATED: dict[str, set[str]] = {
    "loads.I_l": {"objective.design_load", "loads.d_l"},
    "loads.I_l_min": {"objective.design_load", "loads.d_l", "loads.count", "loads.I_l_max"},
    "loads.I_l_max": {"objective.design_load", "loads.d_l", "loads.count", "loads.I_l_min"},
    "loads.count": {"loads.I_l_min", "loads.I_l_max", "grid.points"},
    "grid.points": {"loads"},
    "grid.omega_min": {"grid"},
    "grid.omega_max": {"grid"},
    "controller.filter": {"controller.filter_order"},
    "controller.filter_order": {"controller.filter"},
    "plant.I_m": {"loads.d_l", "controller.filter"},
    "requirements.effort_map": {"requirements.effort_max_db"},
}
for _key in KEYS["plant"]:  # a plant the filter cannot make proper names the filter
    RELATED.setdefault(f"plant.{_key}", set()).add("controller.filter")

#: how a message states an allowed range or set
RANGE = re.compile(r"\[[^\]]*,[^\]]*\]|\([^)]*,[^)]*[\])]|>= ?-?\d|<= ?-?\d|\bpositive\b|\bat most\b|"
                   r"\bat least\b|\bbelow\b|\bone of\b|\bor\b|\d to \d")

# --------------------------------------------------------------------------- running the CLI


@contextlib.contextmanager
def _tripwires() -> Iterator[None]:
    """Refused input must not start any work: the solver, the simulator and the writers raise."""
    import seaopt.report.build
    import seaopt.report.mu
    import seaopt.timedomain.experiments
    from seaopt.tuning.solve import Tuner

    def tripped(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("work started on input that should have been refused")

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Tuner, "tune", tripped)
        mp.setattr(seaopt.report.build, "write_report", tripped)
        mp.setattr(seaopt.report.mu, "write_mu", tripped)
        mp.setattr(seaopt.timedomain.experiments, "chirp_experiment", tripped)
        yield


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _tripwires():
        try:
            rc = main(argv)
        except SystemExit as stop:  # --help only; anything else is a bug
            raise AssertionError(f"main({argv!r}) called sys.exit({stop.code!r})") from None
    return rc, out.getvalue(), err.getvalue()


def _refused(argv: list[str]) -> str:
    """Run ``argv``: exit 2, nothing on stdout, one line ``seaopt: error: ...`` on stderr (returned)."""
    rc, out, err = _run(argv)
    assert "Traceback" not in err, err
    assert rc == 2, (argv, rc, err)
    assert out == "", (argv, out)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("seaopt: error: ") and lines[0][15:].strip(), (argv, err)
    return lines[0]


# --------------------------------------------------------------------------- writing TOML


class Raw(str):
    """A TOML literal written as it is (an integer Python cannot print, a date)."""


def _value(v: Any) -> str:
    if isinstance(v, Raw):
        return str(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _dumps(data: dict[str, Any]) -> str:
    lines = [f"{k} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]", *(f"{k} = {_value(v)}" for k, v in table.items())]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- bad values

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
HUGE = st.sampled_from([1e300, -1e300, 1e30, 1.7976931348623157e308, 10**30, -(10**30), 10**400])
NEGATIVE = st.floats(min_value=-1e6, max_value=-1e-12) | st.integers(min_value=-(10**6), max_value=-1)
WRONG_TYPE = st.sampled_from(["nan", "inf", "1e300", "abc", "", "0.04", True, False, {"x": 1}, [1.0, 2.0],
                              ["a"], [[1.0]]])
EMPTY = st.just([])
#: TOML literals: integers beyond Python's 4300 printable digits, beyond a float, dates and times
RAW = st.sampled_from([Raw("1" + "0" * 5000), Raw("0x" + "f" * 5000), Raw("-0b1" + "0" * 1100), Raw("1e400"),
                       Raw("-1e400"), Raw("+inf"), Raw("-nan"), Raw("1979-05-27"), Raw("07:32:00"),
                       Raw("1979-05-27T07:32:00Z"), Raw("0o777777777777777777777777777777777777")])
EDGES = st.sampled_from([0, 0.0, 1e-300, 2**63])
BAD_VALUES = NON_FINITE | HUGE | NEGATIVE | WRONG_TYPE | EMPTY | RAW | EDGES
BAD_PAIRS = st.sampled_from([[], [1.0], [0.0, 1.0, 2.0], [5.0, 1.0], [1.0, 1.0], [-1.0, 5.0], [0.0, 1e300],
                             [0.0, math.nan], [math.inf, 1.0], ["a", 1.0], [0.0, True], [0.0, [1.0]],
                             [0, 10**400], "0, 20", 20.0])
BAD_LOAD_LISTS = st.sampled_from([[], [math.nan], [1e300], [-1.0], [0.0], [0.04, 0.04], ["x"], [True],
                                  [[0.04]], [0.04] * 300, [10**400], {"a": 0.04}])


def _finite(v: Any) -> bool:
    """A number (a float or an integer of any size, not NaN or infinite)."""
    if isinstance(v, Raw):  # the huge integers
        return v[:2] in ("10", "0x", "0o")
    return isinstance(v, int) and not isinstance(v, bool) or isinstance(v, float) and math.isfinite(v)


@st.composite
def mutated(draw: st.DrawFn) -> tuple[str, bytes, set[str], bool]:
    """A problem file with one random defect: (what, bytes, fields it may name, number out of range)."""
    base = draw(st.sampled_from(sorted(TEXTS)))
    data = json.loads(json.dumps(DATA[base]))  # a deep copy
    kind = draw(st.sampled_from(["replace"] * 6 + ["drop", "unknown_key", "unknown_table", "table_as_value",
                                                   "bad_name", "text"]))
    if kind == "replace":
        table = draw(st.sampled_from(sorted(KEYS)))
        key = draw(st.sampled_from(KEYS[table]))
        if (table, key) in (("bounds", "Kp"), ("bounds", "Kd"), ("bounds", "wc")):
            value = draw(BAD_PAIRS | BAD_VALUES)
        elif (table, key) == ("loads", "I_l"):
            value = draw(BAD_LOAD_LISTS | BAD_VALUES)
        else:
            value = draw(BAD_VALUES)
        data.setdefault(table, {})[key] = value
        if table == "loads" and key in ("I_l_min", "I_l_max", "count"):  # not both forms
            data["loads"].pop("I_l", None)
            data["loads"].setdefault("I_l_min", 0.04)
            data["loads"].setdefault("I_l_max", 10.0)
            data["loads"].setdefault("count", 7)
        numeric = _finite(value) or isinstance(value, list) and bool(value) and all(map(_finite, value)) \
            and len(set(map(str, value))) == len(value)  # a repeated inertia is no range error
        fields = {f"{table}.{key}"} | RELATED.get(f"{table}.{key}", set())
        return f"{base}: {table}.{key} = {_value(value)}", _dumps(data).encode(), fields, numeric
    if kind == "drop":
        key = draw(st.sampled_from([k for k in KEYS["plant"] if k != "d_cm"]))
        data["plant"].pop(key, None)
        return f"{base}: no plant.{key}", _dumps(data).encode(), {f"plant.{key}"}, False
    if kind == "unknown_key":
        table = draw(st.sampled_from(sorted(KEYS)))
        key = draw(st.sampled_from(["solver", "Kp", "max_iter", "I_L", "omega", "point", "kind", "level"]))
        assume(key not in KEYS[table])
        data.setdefault(table, {})[key] = draw(st.sampled_from([1, 1.5, "x", True]))
        return f"{base}: unknown {table}.{key}", _dumps(data).encode(), {f"{table}.{key}"}, False
    if kind == "unknown_table":
        name = draw(st.sampled_from(["solver", "design", "Plant", "load", "ipopt", "requirement"]))
        data[name] = {"x": 1}
        return f"{base}: unknown [{name}]", _dumps(data).encode(), {name}, False
    if kind == "table_as_value":
        table = draw(st.sampled_from(sorted(KEYS)))
        data[table] = draw(st.sampled_from([1.0, "x", [1.0], True]))
        fields = {table} | ({"loads", "plant.n"} if table == "plant" else set())
        return f"{base}: {table} = {data[table]!r}", _dumps(data).encode(), fields, False
    if kind == "bad_name":
        data["name"] = draw(st.sampled_from([1, 1.5, True, ["x"], {"a": 1}]))
        return f"{base}: name = {data['name']!r}", _dumps(data).encode(), {"name"}, False
    return _text_mutation(draw, base)


def _text_mutation(draw: st.DrawFn, base: str) -> tuple[str, bytes, set[str], bool]:
    """A defect of the text itself: the message names the file, and the line where there is one."""
    text = TEXTS[base]
    raw = text.encode()
    kind = draw(st.sampled_from(["duplicate_table", "duplicate_key", "garbage", "bom", "utf16", "truncate",
                                 "blank", "nul"]))
    if kind == "duplicate_table":
        table = draw(st.sampled_from([t for t in KEYS if f"[{t}]" in text]))
        return f"{base}: [{table}] twice", raw + f"\n[{table}]\n".encode(), {table}, False
    lines = text.splitlines(keepends=True)
    if kind == "duplicate_key":
        at = draw(st.sampled_from([i for i, line in enumerate(lines) if re.match(r"^\w+ *=", line)]))
        key = lines[at].split("=")[0].strip()
        return f"{base}: {key} twice", "".join(lines[: at + 1] + lines[at:]).encode(), {key}, False
    if kind == "garbage":
        at = draw(st.integers(0, len(raw)))
        junk = draw(st.binary(min_size=1, max_size=8))
        return f"{base}: {junk!r} at byte {at}", raw[:at] + junk + raw[at:], set(), False
    if kind == "bom":  # allowed: the file is valid; a defect after it must still be found
        return f"{base}: BOM", b"\xef\xbb\xbf" + raw.replace(b"k_g = ", b"k_g = -"), {"plant.k_g"}, True
    if kind == "utf16":
        return f"{base}: UTF-16", text.encode("utf-16"), {"UTF-16"}, False
    if kind == "truncate":
        at = draw(st.integers(0, len(raw) - 1))
        return f"{base}: truncated at {at}", raw[:at], set(), False
    if kind == "nul":
        at = draw(st.integers(0, len(raw)))
        return f"{base}: NUL at {at}", raw[:at] + b"\x00" + raw[at:], set(), False
    blank = draw(st.sampled_from([b"", b"\n\n", b"   \t\n", b"# only a comment\n"]))
    return f"{base}: blank", blank, set(), False


# --------------------------------------------------------------------------- (a) problem files


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("bad_input")
    shutil.copytree(ROOT / "problems" / "data", folder / "data")  # what `plant.frf` names, relative
    return folder


def _check_named(line: str, fields: set[str], numeric: bool, what: str) -> None:
    if fields:
        assert any(f in line for f in fields), (what, line)
    if numeric:
        assert RANGE.search(line), (what, line)


@SETTINGS
@given(case=mutated())
def test_mutated_problem_files_are_refused_in_one_line(workdir, case):
    what, raw, fields, numeric = case
    path = workdir / "mutated.toml"
    path.write_bytes(raw)
    try:
        load_problem(path)
    except SeaoptError as err:
        message = str(err)
    else:  # still a valid problem: it must evaluate without a traceback (and no solve starts)
        rc, out, err = _run(["evaluate", str(path), "--kp", "3", "--wc", "105.4", "--no-check", "--json"])
        assert "Traceback" not in err and rc in (0, 1, 2), (what, rc, err)
        if rc == 2:
            assert len(err.splitlines()) == 1 and out == "", (what, err)
        return
    assert "\n" not in message and message.startswith(str(path)), (what, message)
    for command in (["evaluate", str(path), "--kp", "3", "--wc", "105.4"], ["tune", str(path), "--json"]):
        line = _refused(command)
        assert line == f"seaopt: error: {message}", (what, line)
    _check_named(message, fields, numeric, what)
    if not fields:  # a defect of the text: where it is
        assert "line" in message or "empty" in message or "required" in message or "must" in message, (
            what, message)


# --------------------------------------------------------------------------- (b) command lines

KP_BAD = ["nan", "inf", "-inf", "-1", "-1e-300", "1e300", "1e6", "1001", "abc", "", "1e", "0x10", "--1",
          str(10**400)]
KD_BAD = ["nan", "inf", "-1", "1e300", "11", "x", ""]
WC_BAD = ["nan", "inf", "0", "-1", "-0.0", "1e-9", "1e300", "1e7", "x", "", "1e400"]
SIM_WC_BAD = [*WC_BAD, "2e4", "12567"]
DURATION_BAD = ["nan", "inf", "0", "-1", "0.001", "1e9", "1e300", "x", ""]
DELAY_BAD = ["-1", "1.5", "1e3", str(10**9), "1000000", "x", "", "nan"]
SEED_BAD = ["-1", str(2**32), str(10**30), "1.5", "x", "", "nan"]
TIME_BAD = ["0", "-1", "1e-9", "1e6", "nan", "inf", "x", ""]

#: what each numeric option's refusal must name besides the option (its range)
BAD_OPTIONS: dict[str, dict[str, list[str]]] = {
    "evaluate": {"--kp": KP_BAD, "--kd": KD_BAD, "--wc": WC_BAD, "--kd-rule": ["fits", "", "FIT"]},
    "tune": {"--mode": ["Free", "", "rules", "exact"], "--time-limit": TIME_BAD},
    "simulate": {"--kp": KP_BAD, "--kd": KD_BAD, "--wc": SIM_WC_BAD, "--duration": DURATION_BAD,
                 "--delay-samples": DELAY_BAD, "--seed": SEED_BAD},
    "mu": {},
    "report": {},
}
GOOD: dict[str, list[str]] = {
    "evaluate": ["--kp", "3", "--wc", "105.4"],
    "tune": [],
    "simulate": ["--kp", "4.6", "--wc", "542"],
    "mu": [],
    "report": [],
}
REQUIRED = {"evaluate": ["--kp", "--wc"], "simulate": ["--out"], "mu": ["--out"], "report": ["--out"]}
#: options that take a value
VALUED = {"evaluate": ["--kp", "--kd", "--wc", "--kd-rule"], "tune": ["--mode", "--plot", "--time-limit"],
          "simulate": ["--kp", "--kd", "--wc", "--duration", "--delay-samples", "--seed", "--out"],
          "mu": ["--out"], "report": ["--out"]}
UNKNOWN = ["--sed", "--kp2", "-x", "--jsonn", "--plot-dir", "--synthesise", "--Kp", "--mode=free"]


@st.composite
def command_lines(draw: st.DrawFn, workdir: Path) -> tuple[list[str], list[str]]:
    """A command line with at least one defect, and the words its refusal may name."""
    command = draw(st.sampled_from(sorted(GOOD)))
    problem = str(PAPER)
    options = list(GOOD[command])
    if command in ("simulate", "mu", "report"):
        options += ["--out", str(workdir / "out")]
    names: list[str] = []
    defects = draw(st.lists(st.sampled_from(["option", "option", "option", "unknown", "missing", "file",
                                             "no_value", "out", "command", "extra"]),
                            min_size=1, max_size=3))
    bad = BAD_OPTIONS[command]
    # an option without its value last (else it would take the next word), a wrong command after it
    for defect in sorted(defects, key=lambda d: {"no_value": 1, "command": 2}.get(d, 0)):
        if defect == "option" and bad:
            option = draw(st.sampled_from(sorted(bad)))
            value = draw(st.sampled_from(bad[option]))
            options += [f"{option}={value}"] if value.startswith("-") or not value else [option, value]
            names.append(option)
        elif defect == "unknown" or (defect == "option" and not bad):
            option = draw(st.sampled_from(UNKNOWN))
            options += [option, "1"] if draw(st.booleans()) else [option]
            names += [option.split("=")[0], "unrecognized", "ambiguous", "invalid choice"]
        elif defect == "missing" and command in REQUIRED and any(o in options for o in REQUIRED[command]):
            option = draw(st.sampled_from([o for o in REQUIRED[command] if o in options]))
            at = options.index(option)
            del options[at: at + 2]
            names += [option, "together"]
        elif defect == "file":
            problem = draw(st.sampled_from([
                str(workdir / "missing.toml"), str(workdir), "/dev/null", str(workdir / "empty.toml"),
                str(workdir / "garbage.toml"), str(workdir / "empty.toml" / "x.toml"), ""]))
            names.append(problem or "file name is empty")
        elif defect == "no_value":
            option = draw(st.sampled_from(VALUED[command]))
            options.append(option)  # last: argparse wants its value
            names += [option, "expected one argument"]
        elif defect == "out" and command != "evaluate":
            option = "--plot" if command == "tune" else "--out"
            options += [option, draw(st.sampled_from([
                str(workdir / "empty.toml" / "sub"), "", " ", "/dev/null", str(workdir / "empty.toml")]))]
            names += ["cannot write", "output directory must be a path"]
        elif defect == "command":
            command = draw(st.sampled_from(["", "tun", "Tune", "evaluat", "help", "--kp"]))
            names += ["invalid choice", "required", "unrecognized", *([command] if command else [])]
        elif defect == "extra":
            options += ["extra.toml"]
            names += ["unrecognized arguments: extra.toml"]
    if not names:  # every defect drawn was not applicable: at least an unknown option
        options += ["--sed"]
        names += ["--sed"]
    argv = [command, problem, *options] if command else [problem, *options]
    return argv, names


@pytest.fixture(scope="module")
def cli_dir(workdir: Path) -> Path:
    d = workdir / "cli"
    d.mkdir()
    (d / "empty.toml").write_text("")
    (d / "garbage.toml").write_bytes(b"\x00\xff\xfe[plant\n")
    return d


@SETTINGS
@given(data=st.data())
def test_random_command_lines_are_refused_in_one_line(cli_dir, data):
    argv, names = data.draw(command_lines(cli_dir))
    line = _refused(argv)
    assert any(n in line for n in names), (argv, line)
    for option in ("--kp", "--kd", "--wc", "--duration", "--delay-samples", "--seed"):
        if f"argument {option}: must be" in line or line.startswith(f"seaopt: error: {option}: "):
            assert RANGE.search(line), (argv, line)


ISSUE_COMMANDS = [
    # (arguments, phrase of the one-line message): the issue's examples and what the campaign found
    (["evaluate", str(PAPER), "--kp", "1e300", "--wc", "105.4"], "--kp: `design.Kp` must be in [0, 1e3]"),
    (["evaluate", str(PAPER), "--kp", "3", "--wc", "0"],
     "--wc: `design.wc` must be positive (in [1e-3, 1e6]"),
    (["evaluate", str(PAPER), "--kp", "nan", "--wc", "105.4"],
     "argument --kp: must be a finite number (design.Kp is in [0, 1e3]), got 'nan'"),
    (["evaluate", str(PAPER), "--kp", "3", "--kd", "inf", "--wc", "105.4"],
     "argument --kd: must be a finite number (design.Kd is in [0, 10] s), got 'inf'"),
    (["evaluate", str(PAPER), "--kp", "-1", "--wc", "105.4"], "--kp: `design.Kp` must be >= 0"),
    (["simulate", str(PAPER), "--seed", "-1", "--out", "unused"],
     "argument --seed: must be an integer in [0, 4294967295], got '-1'"),
    (["simulate", str(PAPER), "--duration", "1e9", "--out", "unused"], "it fits with --duration at most"),
    (["simulate", str(PAPER), "--delay-samples", str(10**9), "--out", "unused"],
     "argument --delay-samples: must be an integer in [0, 1000000]"),
    (["evaluate", str(ROOT / "problems"), "--kp", "3", "--wc", "105.4"],
     "is a directory, not a problem file"),
    (["evaluate", "/dev/null", "--kp", "3", "--wc", "105.4"], "is not a regular file"),
    (["evaluate", "", "--kp", "3", "--wc", "105.4"], "the problem file name is empty"),
    (["report", str(PAPER), "--out", ""], "the output directory must be a path, got ''"),
    (["tune", str(PAPER), "--plot", " "], "the output directory must be a path, got ' '"),
    # an unknown option names the subcommand whose usage lists the right ones
    (["evaluate", str(PAPER), "--kp", "3", "--wc", "105.4", "--sed", "1"],
     "unrecognized arguments: --sed 1 (see `seaopt evaluate --help`)"),
]


@pytest.mark.parametrize(("argv", "phrase"), ISSUE_COMMANDS, ids=range(len(ISSUE_COMMANDS)))
def test_bad_command_lines(argv, phrase):
    assert phrase in _refused(argv)


ISSUE_FILES = [
    # (replace in paper.toml, by, phrase of the message): the issue's examples and what the campaign found
    ("k_g = 1.0e4", "k_g = 1e300", "`plant.k_g` must be in [1, 1e8] N m/rad, got 1e+300"),
    ("k_g = 1.0e4", "k_g = 1" + "0" * 400,
     "`plant.k_g` must be in [1, 1e8] N m/rad, got an integer of 401 digits"),
    ("k_g = 1.0e4", "k_g = 1" + "0" * 5000,
     "line 11: not valid TOML: an integer literal of more than 4300 digits in `plant.k_g`, which "
     "must be in [1, 1e8]"),
    ("I_l = [0.04]", "I_l = [1e300]", "`loads.I_l` must be in [1e-5, 1e5] kg m^2"),
    ("I_l = [0.04]", "I_l = [0.04, 0.04]", "`loads.I_l` must hold different inertias"),
    ("I_l = [0.04]", "I_l = [0.04]\ncount = 7", "`loads.I_l` and `loads.count`: give either"),
    ("points = 200", "points = 1e8", "`grid.points` must be an integer in [10, 5000], got 100000000.0"),
    ("points = 200", "points = 100000000", "would take about"),
    ("points = 200", "points = " + "9" * 400,
     "`grid.points` must be an integer in [10, 5000], got an integer of 400"),
    ("omega_max = 1.0e5", "omega_max = 1e300", "`grid.omega_max` must be in [1e-3, 1e7] rad/s"),
    ("wc = [0.0, 1500.0]", "wc = [0, 1e12]", "`bounds.wc[1]` must be in [1, 1e6] rad/s"),
    ("Kp = [0.0, 20.0]", "Kp = [5.0, 1.0]", "`bounds.Kp` must have lower < upper (each in [0, 1e3])"),
    ("bandwidth_min = 40.0", "bandwidth_min = 1e9", "`requirements.bandwidth_min` must be in"),
    ("bandwidth_min = 40.0", "bandwidth_min = " + "1" * 400, "`requirements.bandwidth_min` must be in ["),
    ("bandwidth_min = 40.0", "bandwidth_min = nan",
     "`requirements.bandwidth_min` must be a finite number in ["),
    ("bandwidth_min = 40.0", 'bandwidth_min = "40"', "`requirements.bandwidth_min` must be a number in ["),
    ("design_load = 0.04", "design_load = 10.0", "`objective.design_load` must be one of the loads [0.04]"),
    ("filter_order = 2", "filter_order = 0x" + "f" * 5000,
     "`controller.filter_order` must be an integer in [1, 8] (0 with filter 'none'), got an integer "
     "of about"),
    ('filter = "butterworth"', "filter = 1979-05-27",
     "`controller.filter` must be 'butterworth', 'binomial' or"),
    ("damping_ratio = 0.875", "damping_ratio = 0.875\ndamping_ratio = 0.5",
     "line 23, column 20: not valid TOML: Cannot overwrite a value (in `controller.damping_ratio`)"),
    ("[grid]", "[bounds]", "Cannot declare ('bounds',) twice (in [bounds])"),
    ("d_l = 0.0", "d_l = -1e-300", "`loads.d_l` must be >= 0 (in [0, 1e4] N m s/rad)"),
    ("points = 200", "points = 200\n\n[uncertainty]\nrelative = { k_b = 1.5, I_m = 0.2 }",
     "line 47: `uncertainty.relative.k_b` must be in [0, 1), got 1.5"),
    ("points = 200", "points = 200\n\n[uncertainty]\nrelative = { d_m = 0.1 }\nabsolute = { d_m = [1, 3] }",
     "line 47: `uncertainty.relative.d_m` and `uncertainty.absolute.d_m`: give a field's range either"),
    ("points = 200", 'points = 200\n\n[[uncertainty.variant]]\nmodel = "three_body"',
     "`uncertainty.variant[0].I_g` is required with model = 'three_body' (gear inertia in (0, I_m)"),
]


@pytest.mark.parametrize(("old", "new", "phrase"), ISSUE_FILES, ids=range(len(ISSUE_FILES)))
def test_bad_problem_files(tmp_path, old, new, phrase):
    text = PAPER.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    line = _refused(["evaluate", str(path), "--kp", "3", "--wc", "105.4"])
    assert phrase in line and line.startswith(f"seaopt: error: {path}"), line


def test_byte_order_mark_then_a_defect(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.read_bytes().replace(b"k_b = 5714.0", b"k_b = -1"))
    assert "line 12: `plant.k_b` must be positive (in [1, 1e6] N m/rad), got -1.0" in _refused(
        ["tune", str(path)])
