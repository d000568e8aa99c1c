"""One progress display for every long job (dynamic solves, reports, batches).

On a terminal it is one updating line (``tqdm``); elsewhere (a log, CI, a pipe) it prints plain
lines, one every ``interval`` seconds and one at the end, so logs stay readable.

    with Progress("moco-2d-tracking", unit="it") as progress:
        for ...:
            progress.update(objective=1.53, violation=2e-4)
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import IO, Any

__all__ = ["Progress", "format_fields"]


def format_fields(fields: Mapping[str, Any]) -> str:
    """``objective 1.53040, violation 2.0e-04`` from ``{"objective": 1.5304, ...}`` (floats
    with 6 significant digits; names with underscores as spaces)."""
    parts = []
    for name, value in fields.items():
        if isinstance(value, float):
            text = f"{value:.2e}" if name.endswith("violation") else f"{value:.6g}"
        else:
            text = str(value)
        parts.append(f"{name.replace('_', ' ')} {text}")
    return ", ".join(parts)


def _duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes, seconds = divmod(int(round(seconds)), 60)
    return f"{minutes} min {seconds:02d} s"


class Progress:
    """Progress of ``label``: counts, optional total (then an estimate of the time left), and
    named fields shown beside the count.

    Parameters
    ----------
    label : what is running (shown first, in brackets on plain lines).
    total : the number of steps expected (for a solver, its typical iteration count: the
        estimate of the time left then assumes it; past it, the line says so), or None.
    unit : name of a step (``"it"``, ``"trial"``).
    stream : where to write (default ``sys.stderr``).
    interval : seconds between plain lines (not on a terminal).
    terminal : force the terminal (True) or plain (False) display; default: whether
        ``stream`` is a TTY.
    """

    def __init__(self, label: str, *, total: int | None = None, unit: str = "it",
                 stream: IO[str] | None = None, interval: float = 10.0,
                 terminal: bool | None = None) -> None:
        self.label, self.total, self.unit = label, total, unit
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.count = 0
        self.fields: dict[str, Any] = {}
        self.started = time.perf_counter()
        self._last_line = -float("inf")
        if terminal is None:
            isatty = getattr(self.stream, "isatty", None)
            terminal = bool(isatty and isatty())
        self._bar = None
        if terminal:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit=unit, file=self.stream,
                             dynamic_ncols=True, leave=True)

    # ------------------------------------------------------------------------------------------
    def elapsed(self) -> float:
        """s since the start."""
        return time.perf_counter() - self.started

    def time_left(self) -> float | None:
        """s, estimated from the mean rate so far (None without a total, before a step is
        done, or once the count has passed the expected total)."""
        if self.total is None or self.count == 0 or self.count >= self.total:
            return None
        return self.elapsed() / self.count * (self.total - self.count)

    def line(self) -> str:
        """The plain progress line as it stands now."""
        count = f"{self.count}/{self.total}" if self.total is not None else str(self.count)
        text = f"[{self.label}] {self.unit} {count}"
        if self.fields:
            text += ", " + format_fields(self.fields)
        text += f", elapsed {_duration(self.elapsed())}"
        left = self.time_left()
        if left is not None:
            text += f", about {_duration(left)} left"
        elif self.total is not None and self.count > self.total:
            text += f", past the {self.total} expected"
        return text

    def update(self, steps: int = 1, **fields: Any) -> None:
        """``steps`` more done (0: only new ``fields``); ``fields`` (e.g. objective, violation)
        replace the shown ones."""
        self.count += steps
        self.fields.update(fields)
        if self._bar is not None:
            self._bar.update(steps)
            if self.fields:
                self._bar.set_postfix_str(format_fields(self.fields), refresh=False)
            return
        now = time.perf_counter()
        if now - self._last_line >= self.interval:
            self._last_line = now
            print(self.line(), file=self.stream, flush=True)

    def close(self, message: str | None = None) -> None:
        """End the display (a last plain line with the final count), then ``message``."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self.count:
            print(self.line(), file=self.stream, flush=True)
        if message:
            print(f"[{self.label}] {message}", file=self.stream, flush=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
