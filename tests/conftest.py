"""Shared fixtures: the report's plant, the designs it compares, and loop specs."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from seaopt.loop.controller import BUTTERWORTH2, NO_DOB, QFilter
from seaopt.loop.model import TABLE1, lumped_actuator, three_body_actuator
from seaopt.loop.responses import LoopSpec

ROOT = Path(__file__).resolve().parent.parent


def lumped_spec(params=TABLE1, filt=BUTTERWORTH2) -> LoopSpec:
    act = lumped_actuator(params)
    return LoopSpec(act, act, filt)


#: loop structures the evaluators must agree on (id -> spec)
SPECS = {
    "table1": lumped_spec(),
    "d_gl>0": lumped_spec(dataclasses.replace(TABLE1, d_gl=5.0)),
    "binomial3": lumped_spec(filt=QFilter(kind="binomial", order=3)),
    "three_body": LoopSpec(three_body_actuator(TABLE1, I_g=0.0789), lumped_actuator(TABLE1), BUTTERWORTH2),
    "pd_only": lumped_spec(filt=NO_DOB),
}


@pytest.fixture(scope="session")
def paper_path() -> Path:
    return ROOT / "problems" / "paper.toml"


@pytest.fixture(params=list(SPECS), ids=list(SPECS))
def spec(request: pytest.FixtureRequest) -> LoopSpec:
    return SPECS[request.param]
