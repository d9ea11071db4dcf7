"""Progress that fits where it goes: a tqdm bar on a terminal, a plain line every few seconds
when stderr is a file or a pipe (a log gets a handful of lines, not a line per update).

Both have the part of tqdm's interface the runs use: ``n``, ``total``, ``refresh()``,
``update()``, ``set_postfix_str()``, ``close()``.
"""

from __future__ import annotations

import sys
import time

LOG_EVERY_S = 10.0


class LineProgress:
    """Writes ``desc: 42% (n/total unit) postfix`` at most every ``every_s`` seconds, and once
    at the end."""

    def __init__(self, total: float, desc: str, unit: str, fmt_n=None, every_s: float = LOG_EVERY_S,
                 file=None):
        self.total, self.desc, self.unit, self.n = total, desc, unit, 0
        self.fmt_n = fmt_n or (lambda v: f"{v:g}")
        self.every_s, self.file = every_s, file or sys.stderr
        self.postfix, self._last, self._start = "", -1e9, time.monotonic()
        self.closed = False

    def _line(self) -> str:
        pct = 100.0 * self.n / self.total if self.total else 100.0
        return (f"{self.desc}: {pct:3.0f}% ({self.fmt_n(self.n)}/{self.fmt_n(self.total)} "
                f"{self.unit}, {time.monotonic() - self._start:.0f} s){self.postfix}")

    def refresh(self, force: bool = False) -> None:
        if self.closed:
            return
        now = time.monotonic()
        if force or now - self._last >= self.every_s:
            line = self._line()
            if line != getattr(self, "_printed", None):
                self._last, self._printed = now, line
                print(line, file=self.file, flush=True)

    def update(self, k: float = 1) -> None:
        self.n += k
        self.refresh()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = text
        if refresh:
            self.refresh()

    def close(self) -> None:
        if not self.closed:
            self.refresh(force=True)
            self.closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress_bar(total: float, desc: str, unit: str, bar_format: str, fmt_n=None, file=None):
    """A tqdm bar if ``file`` (default stderr) is a terminal, else a :class:`LineProgress`."""
    file = file or sys.stderr
    if getattr(file, "isatty", lambda: False)():
        from tqdm.auto import tqdm

        return tqdm(total=total, unit=unit, desc=desc, leave=True, bar_format=bar_format,
                    file=file)
    return LineProgress(total, desc, unit, fmt_n=fmt_n, file=file)


COUNT_FORMAT = "{desc}: {percentage:3.0f}% | {n_fmt}/{total_fmt} {unit} [{elapsed}<{remaining}]"


def counter(total: int, desc: str, unit: str = "run", file=None):
    """A count of finished jobs (a pool's runs, feature tables): a bar on a terminal, a line
    every few seconds in a log; usable as a context manager either way."""
    return progress_bar(total, desc, unit, COUNT_FORMAT, fmt_n=lambda v: f"{v:.0f}", file=file)
