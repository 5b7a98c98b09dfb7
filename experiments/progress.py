"""Progress of long commands on stderr: a tqdm bar when stderr is a terminal (counts, elapsed
and time left), plain one-line messages otherwise (at most one every ``PLAIN_EVERY_S`` s, and
the last), nothing with ``quiet``. Never on stdout, so ``--json`` output stays one object."""

from __future__ import annotations

import sys
import time

from tqdm import tqdm

PLAIN_EVERY_S = 10.0  # seconds between plain progress lines


class Progress:
    """``update()`` once per unit of work (a run, a cell, a stage, an evaluation)."""

    def __init__(self, desc: str, total: int | None = None, *, unit: str = "run",
                 quiet: bool = False, stream=None) -> None:
        self.desc, self.total, self.unit, self.quiet = desc, total, unit, quiet
        self.stream = stream or sys.stderr
        self.n = 0
        self.t0 = time.perf_counter()
        self._last = -PLAIN_EVERY_S
        self._shown = 0  # the count of the last plain line
        self.bar = None
        if not quiet and self.stream.isatty():
            self.bar = tqdm(total=total, desc=desc, unit=unit, file=self.stream,
                            dynamic_ncols=True, smoothing=0.1)

    def message(self, text: str) -> None:
        """A line of its own (a stage starting): above the bar, or plain."""
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.write(f"parksuite: {text}", file=self.stream)
        else:
            self.stream.write(f"parksuite: {text}\n")
            self.stream.flush()

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.perf_counter() - self.t0
        done = self.total is not None and self.n >= self.total
        if now - self._last >= PLAIN_EVERY_S or done:
            self._line(now, done)

    def _line(self, now: float, done: bool) -> None:
        self._last, self._shown = now, self.n
        of = f"/{self.total}" if self.total is not None else ""
        left = (f", about {now / self.n * (self.total - self.n):.0f} s left"
                if self.total and self.n and not done else "")
        self.stream.write(f"parksuite: {self.desc}: {self.n}{of} {self.unit}s, "
                          f"{now:.0f} s{left}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif not self.quiet and self.n != self._shown:  # the final count, once
            self._line(time.perf_counter() - self.t0, True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
