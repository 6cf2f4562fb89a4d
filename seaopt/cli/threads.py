"""One BLAS thread while a CLI command computes.

seaopt's linear algebra is on matrices of order ten: batched eigenvalues of companion matrices,
frequency responses of a few hundred points, python-control's small state spaces. OpenBLAS's
worker threads gain nothing there and compete for the cores. Measured by ``python
benchmarks/threads.py`` on two cores (``benchmarks/results/threads.md``): a verified design of a
problem with a step goal 1.1-1.7 times faster with one thread, and no change on the
frequency-domain problems.

The CLI's process is seaopt's own, so its commands run under :func:`single_blas_thread`. A
library caller chooses for their own process (``OPENBLAS_NUM_THREADS=1``, or
``threadpoolctl.threadpool_limits(1)``).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["THREAD_VARIABLES", "single_blas_thread"]

#: the variables BLAS and OpenMP runtimes read when they load; a user who sets one has chosen
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Limit BLAS to one thread inside the block, unless the environment already says how many.

    The libraries loaded already (numpy's OpenBLAS) are limited through ``threadpoolctl`` and
    restored on exit; those loaded inside the block (scipy's and slycot's, which load with
    python-control) read the environment variables set for its duration, and keep one thread.
    """
    if any(name in os.environ for name in THREAD_VARIABLES):
        yield
        return
    from threadpoolctl import threadpool_limits

    os.environ.update({name: "1" for name in THREAD_VARIABLES})
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
    finally:
        for name in THREAD_VARIABLES:
            os.environ.pop(name, None)
