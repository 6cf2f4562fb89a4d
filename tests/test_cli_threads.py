"""The CLI's one BLAS thread (seaopt/cli/threads.py)."""

from __future__ import annotations

import os

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from seaopt.cli.threads import THREAD_VARIABLES, single_blas_thread


def _blas_threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


@pytest.fixture
def unset(monkeypatch):
    for name in THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)


def test_one_thread_inside_and_the_process_restored_after(unset):
    np.ones((2, 2)) @ np.ones((2, 2))  # numpy's BLAS is loaded
    before = _blas_threads()
    with single_blas_thread():
        assert _blas_threads() and all(n == 1 for n in _blas_threads())
        assert all(os.environ[name] == "1" for name in THREAD_VARIABLES)  # for libraries loaded now
    assert _blas_threads()[:len(before)] == before
    assert not any(name in os.environ for name in THREAD_VARIABLES)


def test_a_users_choice_stands(monkeypatch, unset):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    before = _blas_threads()
    with single_blas_thread():
        assert _blas_threads() == before
        assert "OMP_NUM_THREADS" not in os.environ
