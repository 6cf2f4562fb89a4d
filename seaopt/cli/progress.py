"""Stage lines on stderr for CLI work that takes a while (:class:`Progress`)."""

from __future__ import annotations

import sys
import threading
import time
from types import TracebackType

__all__ = ["Progress", "PROGRESS_AFTER_S", "PROGRESS_HEARTBEAT_S"]

#: stage lines are shown once a command has run this long [s]; a silent stage is repeated this often [s]
PROGRESS_AFTER_S = 2.0
PROGRESS_HEARTBEAT_S = 10.0


class Progress:
    """Stage lines ``[  1.2 s] message`` on stderr for work that takes a while.

    Lines of a command that has run for less than ``after_s`` are held back and shown, with
    their own times, once it has run that long: a quick command prints nothing. A stage that
    stays silent for ``heartbeat_s`` is repeated ("still: ...") every ``heartbeat_s``, since
    some work (a D-K iteration, an IPOPT solve) cannot report from inside. ``quiet`` prints
    nothing. Use it as a context manager: leaving stops the watcher thread.

    Parameters
    ----------
    quiet : bool
        Print nothing.
    after_s : float, optional
        Hold lines back until the command has run this long [s] (default :data:`PROGRESS_AFTER_S`).
    heartbeat_s : float, optional
        Repeat a stage after this many silent seconds [s] (default :data:`PROGRESS_HEARTBEAT_S`).
    """

    def __init__(self, quiet: bool = False, *, after_s: float | None = None,
                 heartbeat_s: float | None = None) -> None:
        self._start = time.perf_counter()
        self._quiet = quiet
        self._after = PROGRESS_AFTER_S if after_s is None else after_s
        self._beat = PROGRESS_HEARTBEAT_S if heartbeat_s is None else heartbeat_s
        self._held: list[tuple[float, str]] = []
        self._shown = False
        self._stage = ""  # the current stage, repeated by the heartbeat ("" after a final line)
        self._last = 0.0  # time of the last line printed [s]
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def __enter__(self) -> Progress:
        if not self._quiet:
            self._thread = threading.Thread(target=self._watch, name="seaopt-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def elapsed(self) -> float:
        """Seconds since the command started."""
        return time.perf_counter() - self._start

    def __call__(self, message: str) -> None:
        """A stage line, shown now if the command has been running for ``after_s``, else held back."""
        if self._quiet:
            return
        now = self.elapsed()
        with self._lock:
            self._stage = message
            if self._shown or now >= self._after:
                self._flush()
                self._print(now, message)
            else:
                self._held.append((now, message))

    def done(self, message: str) -> None:
        """A final line ("wrote ..."), shown whether or not the command was quick."""
        if self._quiet:
            return
        now = self.elapsed()
        with self._lock:
            self._stage = ""
            if self._shown or now >= self._after:  # the held lines first, in order
                self._flush()
            self._print(now, message)

    def _print(self, at: float, message: str) -> None:
        print(f"[{at:5.1f} s] {message}", file=sys.stderr, flush=True)
        self._last = max(self._last, at)

    def _flush(self) -> None:
        self._shown = True
        for at, message in self._held:
            self._print(at, message)
        self._held.clear()

    def _watch(self) -> None:
        if self._stop.wait(max(0.0, self._after - self.elapsed())):
            return
        with self._lock:
            self._flush()
        while not self._stop.wait(0.5):
            now = self.elapsed()
            with self._lock:
                if self._stage and now - self._last >= self._beat:
                    self._print(now, f"still: {self._stage}")
