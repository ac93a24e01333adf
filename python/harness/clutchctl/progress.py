"""The progress bar of long CLI runs and batches, drawn by tqdm (``tqdm.auto``: a widget in a
Jupyter notebook, text on stderr elsewhere).

It draws only on a terminal or in a notebook, and only once the work has taken ``delay``
seconds, so quick runs, pipes and log files stay clean. ``CLUTCHCTL_PROGRESS=1`` forces it on
(e.g. to test it), ``CLUTCHCTL_PROGRESS=0`` off.
"""
from __future__ import annotations

import os
import sys
import time
from typing import IO, Any, Optional

from tqdm.auto import tqdm


class _Bar(tqdm):  # type: ignore[misc]
    """tqdm with a ``{note}`` field: its ``{postfix}`` would read ", note"."""

    note = ""

    @property
    def format_dict(self) -> Any:
        return dict(super().format_dict, note=self.note)


class Progress:
    """``with Progress(n, "simulating") as bar: ... bar.advance(note="config 2")``"""

    WIDTH = 24
    # "label [#################.......] 3/4 note", as the bar has always read.
    FORMAT = "{desc} [{bar:%d}] {n_fmt}/{total_fmt} {note}" % WIDTH

    def __init__(self, total: int, label: str = "", stream: Optional[IO[str]] = None,
                 delay: float = 1.0, enabled: Optional[bool] = None) -> None:
        self.total, self.label, self.delay = max(int(total), 1), label, delay
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            env = os.environ.get("CLUTCHCTL_PROGRESS", "")
            enabled = env == "1" or (env != "0" and (_isatty(self.stream) or _in_notebook()))
        self.enabled = enabled
        self.done = 0
        self.note = ""
        self._start = time.monotonic()
        # Every advance is drawn (mininterval 0): a stage of `simulate` is seconds long, and a
        # batch advances once per chunk. leave=False erases the bar when it closes.
        self._bar: Any = _Bar(total=self.total, desc=label, file=self.stream, disable=not enabled,
                              delay=delay, mininterval=0.0, miniters=1, leave=False, ascii=".#",
                              bar_format=self.FORMAT, dynamic_ncols=False, ncols=79)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def advance(self, n: int = 1, note: str = "") -> None:
        n = min(n, self.total - self.done)
        self.done += n
        self.note = self._bar.note = note
        self._bar.update(n)
        if n == 0:
            self._draw()

    def set_note(self, note: str) -> None:
        """Says what is running now (drawn if the bar is already showing or due)."""
        self.note = self._bar.note = note
        self._draw()

    def _draw(self) -> None:
        # tqdm's refresh() ignores its delay: only once the bar is due.
        if self.enabled and time.monotonic() - self._start >= self.delay:
            self._bar.refresh()

    def close(self) -> None:
        """Erases the bar, so the output that follows starts on a clean line."""
        self._bar.close()


def _isatty(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _in_notebook() -> bool:
    """True in a Jupyter kernel (where stderr is no terminal but tqdm.auto draws a widget)."""
    shell = sys.modules.get("IPython")
    try:
        ip = shell.get_ipython() if shell else None  # type: ignore[attr-defined]
        return ip is not None and "IPKernelApp" in getattr(ip, "config", {})
    except Exception:  # an IPython too old or half set up: no notebook
        return False
