"""The progress display of ``primpc sim``: a tqdm bar on a terminal, plain lines on a log.

On a terminal tqdm redraws one line in place. Written to a file or a pipe, every redraw
becomes a line of its own (a bar redrawn every chunk would leave thousands of
near-identical lines in a campaign trial's log), so a non-terminal stream gets one line
each time another ``every_percent`` of the simulated duration is done (and one at the
end), e.g.::

    sim 0.50/10.00 s (5%), wall 12.1 s, rtf 0.04
"""

from __future__ import annotations

import math
import sys
from typing import TextIO


class SimProgress:
    """Progress over ``total_s`` simulated seconds, written to ``stream`` (stderr).

    :meth:`advance` with the simulated time reached and the wall time spent so far;
    :meth:`close` once at the end. ``terminal`` forces the choice (default: whether
    ``stream`` is a TTY)."""

    def __init__(
        self, total_s: float, stream: TextIO | None = None, *, every_percent: float = 5.0, terminal: bool | None = None
    ) -> None:
        if not (math.isfinite(total_s) and total_s > 0):
            raise ValueError(f"SimProgress.total_s must be finite and > 0, got {total_s!r}")
        if not 0 < every_percent <= 100:
            raise ValueError(f"SimProgress.every_percent must be in (0, 100], got {every_percent!r}")
        self._stream = sys.stderr if stream is None else stream
        self._total_s = float(total_s)
        self._every = float(every_percent)
        self._done_s = 0.0
        self._wall_s = 0.0
        self._next_percent = self._every
        self._printed_percent = 0.0
        if terminal is None:
            isatty = getattr(self._stream, "isatty", None)
            terminal = bool(isatty()) if callable(isatty) else False
        self._bar = None
        if terminal:
            from tqdm import tqdm

            self._bar = tqdm(
                total=self._total_s,
                unit="sim s",
                file=self._stream,
                dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} sim s [{elapsed}<{remaining}{postfix}]",
            )

    @property
    def terminal(self) -> bool:
        return self._bar is not None

    def advance(self, done_s: float, wall_s: float) -> None:
        """Simulated seconds reached (absolute) after ``wall_s`` seconds of wall time."""
        step = done_s - self._done_s
        self._done_s, self._wall_s = done_s, wall_s
        if self._bar is not None:
            # The postfix first without a redraw, then one redraw for both.
            self._bar.set_postfix_str(self._rtf_text(), refresh=False)
            self._bar.update(step)
            return
        percent = 100.0 * done_s / self._total_s
        if percent + 1e-9 >= self._next_percent:
            self._line(percent)
            self._next_percent = (math.floor((percent + 1e-9) / self._every) + 1) * self._every

    def close(self) -> None:
        """End the display (a final line on a log, unless the last one said the same)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            return
        percent = 100.0 * self._done_s / self._total_s
        if self._done_s > 0 and abs(percent - self._printed_percent) > 1e-9:
            self._line(percent)

    def _rtf_text(self) -> str:
        return f"rtf {self._done_s / self._wall_s:.2f}" if self._wall_s > 0 else ""

    def _line(self, percent: float) -> None:
        rtf = self._rtf_text()
        self._stream.write(
            f"sim {self._done_s:.2f}/{self._total_s:.2f} s ({percent:.0f}%), "
            f"wall {self._wall_s:.1f} s{', ' + rtf if rtf else ''}\n"
        )
        self._stream.flush()
        self._printed_percent = percent
