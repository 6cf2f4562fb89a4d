"""Reading a problem file: :func:`load_problem` (the format: :mod:`seaopt.problem`).

The file must be a regular UTF-8 text file (a byte-order mark is allowed) of at most
:data:`~seaopt.problem.budgets.MAX_FILE_BYTES`, valid TOML, and its tables a valid problem
(:func:`~seaopt.problem.tables.problem_from_dict`). Every error is one line starting with the file
and, where it can be found, the line, naming the field and what is allowed.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from pathlib import Path

from ..errors import ProblemFileError, SeaoptError
from .budgets import MAX_FILE_BYTES, shown
from .tables import allowed_range, problem_from_dict
from .tuning_problem import TuningProblem

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_problem"]

# ----------------------------------------------------------------------------- reading the file

_TOML_AT = re.compile(r"^(?P<what>.*) \(at (?:line (?P<line>\d+), column (?P<col>\d+)|end of document)\)$")
_FIELD = re.compile(r"`(?P<table>[A-Za-z_][\w-]*)(?:\.(?P<key>[A-Za-z_][\w-]*))?")
_HEADER = re.compile(r"^\[\s*(?P<name>[\w-]+)\s*\]\s*(#.*)?$")
_KEY = re.compile(r"^(?P<key>[\w-]+)\s*=")


def _line_of(text: str, table: str | None, key: str | None) -> int | None:
    """Line number of ``key`` in ``[table]`` (``key=None``: the header; ``table=None``: top level)."""
    current: str | None = None
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        header = _HEADER.match(line)
        if header:
            current = header["name"]
            if key is None and current == table:
                return number
            continue
        assignment = _KEY.match(line)
        if assignment and key is not None and current == table and assignment["key"] == key:
            return number
    return None


def _field_at(text: str, line: int) -> str:
    """The field written on ``line`` (```table.key```, or ``[table]`` for a header; "" if neither)."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return ""
    current: str | None = None
    for raw in lines[: line - 1]:
        header = _HEADER.match(raw.strip())
        if header:
            current = header["name"]
    here = lines[line - 1].strip()
    header, assignment = _HEADER.match(here), _KEY.match(here)
    if header:
        return f"[{header['name']}]"
    if assignment:
        return f"`{current}.{assignment['key']}`" if current else f"`{assignment['key']}`"
    return ""


def _where(path: Path, text: str, message: str) -> str:
    """``path, line N`` of the field a validation message names first (just ``path`` if not written)."""
    found = _FIELD.search(message)
    line = None
    if found:
        table, key = found["table"], found["key"]
        line = _line_of(text, table, key) if key else (_line_of(text, table, None)
                                                        or _line_of(text, None, table))
    return f"{path}, line {line}" if line else f"{path}"


def _read_text(p: Path) -> str:
    """The text of problem file ``p`` (BOM stripped), or a :class:`ProblemFileError` saying what it is."""
    try:
        info = p.stat()
    except FileNotFoundError:
        raise ProblemFileError(f"problem file not found: {p}") from None
    except OSError as err:
        raise ProblemFileError(f"{p}: cannot read: {err.strerror or err}") from err
    except ValueError as err:  # a NUL byte in the path
        raise ProblemFileError(f"{shown(str(p))}: not a file name: {err}") from err
    if stat.S_ISDIR(info.st_mode):
        raise ProblemFileError(f"{p}: is a directory, not a problem file")
    if not stat.S_ISREG(info.st_mode):  # a device, pipe or socket: reading could block or never end
        raise ProblemFileError(f"{p}: is not a regular file (a problem file is a TOML text file)")
    if info.st_size > MAX_FILE_BYTES:
        raise ProblemFileError(
            f"{p}: is {info.st_size} bytes, more than the {MAX_FILE_BYTES} a problem file may have"
        )
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise ProblemFileError(f"{p}: cannot read: {err.strerror or err}") from err
    try:
        text = raw.decode("utf-8-sig")  # an editor's UTF-8 byte-order mark is not part of the TOML
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        hint = " (it looks like UTF-16; save it as UTF-8)" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise ProblemFileError(
            f"{p}, line {line}: not a text file: byte {raw[err.start]:#04x} is not UTF-8{hint}"
        ) from err
    if not text.strip():
        raise ProblemFileError(f"{p}: is empty (a problem file needs at least a [plant] table)")
    return text


def load_problem(path: str | os.PathLike[str]) -> TuningProblem:
    """Read a problem file (TOML, format in this module's docstring and the README).

    Parameters
    ----------
    path : str or os.PathLike
        The file; UTF-8, a leading byte-order mark is allowed.

    Raises
    ------
    TypeError
        If ``path`` is not a str or path-like.
    ProblemFileError
        If the file does not exist or is not a readable, non-empty regular text file of at most
        :data:`MAX_FILE_BYTES`, is not valid TOML, or holds an unknown key or a wrong type.
    ValidationError
        If a value is outside its allowed range or a size over its budget.

    Every message is one line starting with the file and, where it can be found, the line.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"`path` must be a str or os.PathLike, got {type(path).__name__}")
    if not os.fspath(path).strip():  # Path("") is the current directory
        raise ProblemFileError(f"the problem file name is empty, got {os.fspath(path)!r}")
    p = Path(path)
    text = _read_text(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        at = _TOML_AT.match(str(err))
        if at and at["line"]:
            line = int(at["line"])
            where = f"{p}, line {line}, column {at['col']}"
        else:
            line = text.count("\n") + 1
            where = f"{p}, line {line}" if at else f"{p}"
        field = _field_at(text, line)
        what = f"{at['what'] if at else err}{f' (in {field})' if field else ''}"
        raise ProblemFileError(f"{where}: not valid TOML: {what}") from err
    except ValueError as err:  # Python's own limit on the digits of an integer literal
        long = next((n for n, raw in enumerate(text.splitlines(), 1) if re.search(r"\d{4300}", raw)), 0)
        field = _field_at(text, long) if long else ""
        table, _, key = field.strip("`").partition(".")
        allowed = allowed_range(table, key) if key else ""
        what = f"{f' in {field}' if field else ''}{f', which must be {allowed}' if allowed else ''}"
        raise ProblemFileError(f"{p}{f', line {long}' if long else ''}: not valid TOML: an integer "
                               f"literal of more than 4300 digits{what}") from err
    try:
        return problem_from_dict(data, default_name=p.stem, base=p.parent)
    except SeaoptError as err:  # the same error, now saying where in which file
        message = str(err)
        raise type(err)(f"{_where(p, text, message)}: {message}") from err
