"""SIGTERM ends a training run at the end of its current iteration, its checkpoint saved.

A run started in the background (`nohup ... &`) ignores SIGINT, and SIGTERM's default kills
it wherever it stands; between `GracefulStop.install()` and `restore()` a SIGTERM only sets
`requested`, which the training loop reads between iterations. Outside the main thread
(where Python takes no signal handlers) it does nothing and `requested` stays False.
"""
from __future__ import annotations

import signal
import threading


class GracefulStop:
    def __init__(self) -> None:
        self.requested = False
        self._previous = None

    @classmethod
    def install(cls) -> "GracefulStop":
        self = cls()
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGTERM, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        self.requested = True

    def restore(self) -> None:
        """The SIGTERM handler as it was before install()."""
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)
            self._previous = None
