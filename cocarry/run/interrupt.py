"""Stopping a run from outside: Ctrl-C (SIGINT) and SIGTERM end it at the current tick.

Inside :func:`stop_on_signals`, the first SIGINT or SIGTERM only raises a flag, which the
closed loop reads before each tick (``CarryRun.run(stop=...)``): the run ends cleanly,
then writes its summary (``"interrupted": true``) and its plots. No exception is raised
inside a solver or a compiled call, so none can be mistaken for a controller failure. The
previous handlers come back at once, so a second Ctrl-C interrupts for real (a
``KeyboardInterrupt``), and a second SIGTERM terminates.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Whether, and by which signal, the run was asked to stop; call it to ask."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __call__(self) -> bool:
        return self.signal is not None

    @property
    def exit_code(self) -> int:
        """The shell's code for a process ended by the signal (128 + its number), or 0."""
        return 128 + self.signal if self.signal is not None else 0


@contextlib.contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Catch SIGINT and SIGTERM as stop requests while the block runs (module docstring).

    Outside the main thread (a Ray worker, a test thread) signals cannot be caught: the
    request is then never raised by a signal.
    """
    request = StopRequest()
    previous: dict[int, object] = {}

    def restore() -> None:
        for number, handler in previous.items():
            signal.signal(number, handler)  # type: ignore[arg-type]
        previous.clear()

    def on_signal(number: int, frame: FrameType | None) -> None:
        request.signal = number
        restore()
        sys.stderr.write(
            f"\n{signal.Signals(number).name}: stopping at this tick and writing the "
            "report (send it again to abort)\n"
        )

    if threading.current_thread() is threading.main_thread():
        for number in STOP_SIGNALS:
            previous[number] = signal.getsignal(number)
            signal.signal(number, on_signal)
    try:
        yield request
    finally:
        restore()
