"""A small text progress bar for long command-line runs, written to stderr.

The reproduction runs for tens of seconds; a bar that says what is being
computed and how much is left keeps that bearable.  It draws on one line with
a carriage return when the stream is a terminal, and prints one line per
task otherwise (a log file or a test's captured pipe then reads
cleanly instead of filling with carriage returns).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from rlviz._validation import check_positive_int

__all__ = ["ProgressBar"]


class ProgressBar:
    """Progress over a known number of work units, drawn on ``stream``.

    Parameters
    ----------
    total : int
        The number of work units (for the reproduction: engagements to simulate);
        :meth:`add_total` adds more as they become known.
    stream : file-like, optional
        Where to draw; ``sys.stderr`` by default.
    width : int, optional
        The width of the bar in characters.
    enabled : bool, optional
        False draws nothing (``--quiet``).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> bar = ProgressBar(4, stream=out)
    >>> bar.advance(2, label="pgpe")
    >>> bar.advance(2, label="carla")
    >>> bar.close()
    >>> print(out.getvalue().splitlines()[-1])  # doctest: +ELLIPSIS
    [##############################] 100% carla ...
    """

    def __init__(self, total: int = 0, *, stream: TextIO | None = None, width: int = 30,
                 enabled: bool = True):
        self.total = check_positive_int(total, "total", minimum=0)
        self.width = check_positive_int(width, "width")
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(enabled)
        self.done = 0
        self.label = ""
        self._start = time.perf_counter()
        self._last_draw = -1.0
        self._last_label: str | None = None
        isatty = getattr(self.stream, "isatty", None)
        self._interactive = bool(isatty and isatty())

    def add_total(self, units: int) -> None:
        """Add ``units`` to the work to do (work found to be missing after resuming)."""
        self.total += check_positive_int(units, "units", minimum=0)

    def advance(self, units: int = 1, *, label: str | None = None) -> None:
        """Record ``units`` more finished units (and optionally a new label) and redraw."""
        self.done = min(self.total, self.done + int(units))
        if label is not None:
            self.label = label
        self._draw(final=False)

    def close(self) -> None:
        """Draw the final state and end the line."""
        self._draw(final=True)
        if self.enabled and self._interactive:
            self.stream.write("\n")
            self.stream.flush()

    def _line(self) -> str:
        fraction = self.done / self.total if self.total else 1.0
        filled = int(round(fraction * self.width))
        elapsed = time.perf_counter() - self._start
        if 0 < fraction < 1:
            eta = f", {elapsed / fraction - elapsed:.0f} s left"
        else:
            eta = ""
        bar = "#" * filled + "-" * (self.width - filled)
        return f"[{bar}] {fraction:4.0%} {self.label} ({elapsed:.1f} s{eta})"

    def _draw(self, *, final: bool) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._interactive:
            # Redraw at most ten times a second: a terminal write per epoch would cost more than the epoch.
            if not final and now - self._last_draw < 0.1:
                return
            self.stream.write("\r" + self._line().ljust(79))
        else:
            # One line per task (a new label) and one at the end, so a log reads cleanly.
            if not final and self.label == self._last_label:
                return
            self.stream.write(self._line() + "\n")
            self._last_label = self.label
        self._last_draw = now
        self.stream.flush()
