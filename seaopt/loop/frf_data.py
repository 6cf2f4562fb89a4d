"""Measured frequency responses of an actuator: :class:`FRFData`, read from CSV or python-control.

A CSV file has one header line naming its columns, then one row per frequency::

    omega,mag_db,phase_deg,coherence        # or: omega,re,im  (and optionally std or coherence)
    6.2832,0.0123,-0.35,0.998

- ``omega`` [rad/s]: positive, strictly increasing, at least :data:`MIN_POINTS` rows;
- the response, motor-torque command -> measured torque [N m/N m]: ``mag_db`` (20 log10 |P|) with
  ``phase_deg``, or ``re`` with ``im``;
- optionally ``coherence`` (in (0, 1]) or ``std`` (standard deviation of the complex response, > 0),
  which weight the fit; without either every point weighs the same.

Lines starting with ``#`` are comments. Every error is one line naming the file, the column and,
where it applies, the row.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ProblemFileError
from .model import LOAD_RANGES

__all__ = ["FRFData", "read_frf_csv", "write_frf_csv", "from_frd", "parse_source", "MIN_POINTS",
           "MAX_POINTS"]

#: fewest measured frequencies of one file
MIN_POINTS = 8
#: most measured frequencies of one file
MAX_POINTS = 100_000
_RESPONSES = (("mag_db", "phase_deg"), ("re", "im"))


@dataclass(frozen=True)
class FRFData:
    """One measured frequency response of the plant, motor-torque command -> measured torque.

    Attributes
    ----------
    omega : numpy.ndarray
        Frequencies [rad/s], positive and increasing.
    response : numpy.ndarray
        Complex response [N m/N m] at ``omega``.
    I_l : float or None
        The known load inertia [kg m^2] of the measurement; ``None``: the load was locked.
    coherence : numpy.ndarray or None
        Coherence per point, in (0, 1].
    std : numpy.ndarray or None
        Standard deviation of the complex response per point.
    name : str
        Where it came from (a file name).
    """

    omega: np.ndarray
    response: np.ndarray
    I_l: float | None = None
    coherence: np.ndarray | None = None
    std: np.ndarray | None = None
    name: str = "data"

    def __post_init__(self) -> None:
        _check(self.name, "omega", self.omega, self.response, self.coherence, self.std)
        if self.I_l is not None:
            LOAD_RANGES["I_l"].check("data", "I_l", self.I_l)

    def sigma_log(self) -> np.ndarray:
        """Relative weight of each point: the standard deviation of ``log P`` (arbitrary scale).

        From ``std``: ``std / |P|``; from ``coherence``: ``sqrt((1 - g^2) / g^2)`` (the H1
        estimate's relative error per average), floored at 1e-3; else 1.
        """
        if self.std is not None:
            return self.std / np.abs(self.response)
        if self.coherence is not None:
            g2 = np.clip(self.coherence, 1e-12, 1.0)
            return np.maximum(np.sqrt((1.0 - g2) / g2), 1e-3)
        return np.ones(self.omega.size)


def _check(name: str, col: str, omega: np.ndarray, response: np.ndarray, coherence: np.ndarray | None,
           std: np.ndarray | None) -> None:
    where = f"{name}: column `{col}`"
    if omega.ndim != 1 or response.shape != omega.shape:
        raise ProblemFileError(f"{name}: `omega` and the response must be 1-D of one length")
    if not MIN_POINTS <= omega.size <= MAX_POINTS:
        raise ProblemFileError(f"{where} must have between {MIN_POINTS} and {MAX_POINTS} rows, "
                               f"got {omega.size}")
    _finite(name, "omega", omega)
    _finite(name, "response", response.real + response.imag)
    if not np.all(omega > 0.0):
        raise ProblemFileError(f"{where} must be > 0 rad/s, got {omega[~(omega > 0.0)][0]!r} at row "
                               f"{int(np.argmax(~(omega > 0.0))) + 1}")
    step = np.diff(omega)
    if not np.all(step > 0.0):
        row = int(np.argmax(~(step > 0.0))) + 2
        raise ProblemFileError(f"{where} must be strictly increasing, row {row} is {omega[row - 1]!r} after "
                               f"{omega[row - 2]!r}")
    if not np.all(np.abs(response) > 0.0):
        raise ProblemFileError(f"{name}: the response must be non-zero at every frequency")
    for label, values, lo, hi, allowed in (("coherence", coherence, 0.0, 1.0, "in (0, 1]"),
                                           ("std", std, 0.0, math.inf, "> 0")):
        if values is None:
            continue
        _finite(name, label, values)
        if values.shape != omega.shape or not np.all((values > lo) & (values <= hi)):
            raise ProblemFileError(f"{name}: column `{label}` must be {allowed} in every row")


def _finite(name: str, col: str, values: np.ndarray) -> None:
    bad = ~np.isfinite(values)
    if np.any(bad):
        raise ProblemFileError(f"{name}: column `{col}` must be a finite number in every row, got "
                               f"{values[bad][0]!r} at row {int(np.argmax(bad)) + 1}")


def read_frf_csv(path: str | Path, I_l: float | None = None) -> FRFData:
    """Read a measured response (module docstring for the format); ``I_l``: its known load [kg m^2]."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as err:
        raise ProblemFileError(f"{path}: cannot read: {err.strerror or err}") from err
    except UnicodeDecodeError as err:
        raise ProblemFileError(f"{path}: not UTF-8 text ({err.reason})") from err
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ProblemFileError(f"{path}: no header line (columns omega and mag_db, phase_deg or re, im)")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    columns = {h: i for i, h in enumerate(header)}
    pair = next((p for p in _RESPONSES if all(c in columns for c in p)), None)
    missing = "omega" if "omega" not in columns else None
    if missing or pair is None:
        need = missing or "mag_db and phase_deg, or re and im"
        raise ProblemFileError(f"{path}: missing column `{need}` (header: {', '.join(header)})")
    unknown = [h for h in header if h not in {"omega", *pair, "coherence", "std"}]
    if unknown:
        raise ProblemFileError(f"{path}: unknown column `{unknown[0]}`; allowed: omega, mag_db, phase_deg, "
                               "re, im, coherence, std")
    if "coherence" in columns and "std" in columns:
        raise ProblemFileError(f"{path}: give column `coherence` or `std`, not both")
    values = {h: _column(path, rows[1:], h, columns[h]) for h in header}
    if pair == ("mag_db", "phase_deg"):
        response = 10.0 ** (values["mag_db"] / 20.0) * np.exp(1j * np.radians(values["phase_deg"]))
    else:
        response = values["re"] + 1j * values["im"]
    return FRFData(values["omega"], response, I_l, values.get("coherence"), values.get("std"), str(path))


def _column(path: Path, rows: list[list[str]], name: str, index: int) -> np.ndarray:
    out = np.empty(len(rows))
    for k, row in enumerate(rows):
        try:
            out[k] = float(row[index])
        except (IndexError, ValueError):
            cell = row[index] if index < len(row) else ""
            raise ProblemFileError(f"{path}: column `{name}` must be a number in every row, got {cell!r} "
                                   f"at row {k + 1}") from None
    return out


def write_frf_csv(data: FRFData, path: str | Path, comment: str = "") -> Path:
    """Write ``data`` as ``omega,re,im`` (and ``coherence`` or ``std``), full precision."""
    path = Path(path)
    extra = "coherence" if data.coherence is not None else "std" if data.std is not None else None
    head = ["omega", "re", "im", *([extra] if extra else [])]
    lines = [f"# {ln}" for ln in comment.splitlines()] + [",".join(head)]
    weights = data.coherence if data.coherence is not None else data.std
    for k in range(data.omega.size):
        row = [data.omega[k], data.response[k].real, data.response[k].imag]
        if weights is not None:
            row.append(weights[k])
        lines.append(",".join(repr(float(v)) for v in row))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def from_frd(frd: Any, I_l: float | None = None, name: str = "frd") -> FRFData:
    """A single-input single-output python-control ``FrequencyResponseData`` as :class:`FRFData`."""
    omega = np.asarray(frd.omega, dtype=float)
    # python-control 0.10.1 renamed ``fresp`` to ``frdata`` (the old name warns)
    raw = frd.frdata if hasattr(frd, "frdata") else frd.fresp
    response = np.asarray(raw, dtype=complex).reshape(-1, omega.size)
    if response.shape[0] != 1:
        raise ProblemFileError(f"{name}: a FrequencyResponseData of one input and one output is needed")
    return FRFData(omega, response[0], I_l, name=name)


def parse_source(text: str) -> tuple[str, float | None]:
    """A data argument: ``"FILE"`` (load locked) or ``"FILE@0.3"`` (a known load of 0.3 kg m^2)."""
    head, sep, tail = text.rpartition("@")
    if not sep:
        return text, None
    try:
        value = float(tail)
    except ValueError:
        raise ProblemFileError(f"`{text}`: the load after @ must be a number [kg m^2], "
                               f"got {tail!r}") from None
    if not math.isfinite(value):
        raise ProblemFileError(f"`{text}`: the load after @ must be finite, got {tail!r}")
    return head, value
