"""Progress feedback for ``optisight run`` and ``optisight eval``.

On a terminal, ``run`` keeps one status line (FSM state, step, simulated time, collisions) and
``eval`` a tqdm bar with the success so far per category and an ETA. When stdout is not a
terminal (a log file, CI), both write plain lines instead: ``run`` one per state change and
every :data:`PLAIN_EVERY_STEPS` steps, ``eval`` one per finished episode. ``--quiet`` turns
both off. Progress goes to stderr; the results stay on stdout.
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict
from typing import IO, Any

PLAIN_EVERY_STEPS = 25
"""In plain mode, ``run`` writes a line at least every this many steps."""

CATEGORY_ABBREV_CHARS = 4
"""Characters kept of each word of a category name in the progress bar."""


def interactive() -> bool:
    """True when stdout is a terminal (then progress redraws one line)."""
    isatty = getattr(sys.stdout, "isatty", None)
    return bool(isatty and isatty())


def short_category(name: str) -> str:
    """A compact category label for the bar.

    >>> short_category("semantic-disambiguation")
    'sema-disa'
    """
    return "-".join(w[:CATEGORY_ABBREV_CHARS] for w in name.split("-"))


def format_eta(seconds: float) -> str:
    """``1h02m``, ``4m05s`` or ``12s``.

    >>> format_eta(3725), format_eta(245), format_eta(12.4)
    ('1h02m', '4m05s', '12s')
    """
    s = max(0, round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class RunProgress:
    """Status of one episode: ``state  step N  t=..s  collisions K``.

    Args:
        stream: Where to write (stderr by default).
        tty: Redraw one line (default: stdout is a terminal) or write plain lines.
    """

    def __init__(self, stream: IO[str] | None = None, tty: bool | None = None) -> None:
        self.stream = stream or sys.stderr
        self.tty = interactive() if tty is None else tty
        self.collisions = 0
        self._state: str | None = None
        self._last_line_step = 0

    def __call__(self, decision: Any, result: Any) -> None:
        """Update after one executed action (the runner's ``on_step`` arguments)."""
        self.collisions += int(result.collided)
        obs, state = result.observation, decision.state.value
        text = f"{state:>8}  step {obs.step:4d}  t={obs.time_s:6.1f}s  collisions {self.collisions}"
        if self.tty:
            self.stream.write(f"\r{text}   ")
        elif state != self._state or obs.step - self._last_line_step >= PLAIN_EVERY_STEPS:
            self.stream.write(text.strip() + "\n")
            self._last_line_step = obs.step
        self._state = state
        self.stream.flush()

    def end(self) -> None:
        """Finish the status line."""
        if self.tty and self._state is not None:
            self.stream.write("\n")
            self.stream.flush()


class EvalProgress:
    """Progress of a suite: episodes done, success per category so far, ETA.

    Call with ``(record, resumed)`` (the ``on_progress`` hook of
    :func:`optisight.evaluation.suite_runner.run_suite`); :meth:`close` at the end.

    Args:
        total: Episodes requested (resumed ones included).
        stream: Where to write (stderr by default).
        tty: A tqdm bar (default: stdout is a terminal) or one plain line per episode.
    """

    def __init__(self, total: int, stream: IO[str] | None = None, tty: bool | None = None) -> None:
        self.total = total
        self.stream = stream or sys.stderr
        self.tty = interactive() if tty is None else tty
        self.done: dict[str, int] = defaultdict(int)
        self.succeeded: dict[str, int] = defaultdict(int)
        self.resumed = 0
        self.finished = 0
        self._t0 = time.monotonic()
        self._bar: Any = None
        if self.tty:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="episode", file=self.stream, dynamic_ncols=True)

    def __call__(self, record: Any, resumed: bool) -> None:
        """Count one episode record."""
        self.done[record.category] += 1
        ok = record.metrics is not None and record.metrics.success
        self.succeeded[record.category] += int(ok)
        if resumed:
            self.resumed += 1
        else:
            self.finished += 1
        if self._bar is not None:
            if resumed:  # counted as done before the session: not part of the rate
                self._bar.initial += 1
                self._bar.n += 1
                self._bar.last_print_n += 1
            else:
                self._bar.update(1)
            self._bar.set_postfix_str(self.summary(), refresh=True)
            return
        if resumed:
            return
        outcome = record.metrics.outcome if record.metrics is not None else "error"
        eta = self.eta_s()
        self.stream.write(
            f"[{self.resumed + self.finished}/{self.total}] {record.scenario_id} seed "
            f"{record.seed}: {outcome} | {self.summary()}"
            + (f" | ETA {format_eta(eta)}" if eta is not None else "")
            + "\n"
        )
        self.stream.flush()

    def summary(self) -> str:
        """``success 7/9 | sing-obst 3/3 part-obse 4/6`` (successes / episodes so far)."""
        ok, n = sum(self.succeeded.values()), sum(self.done.values())
        cats = " ".join(
            f"{short_category(c)} {self.succeeded[c]}/{self.done[c]}" for c in self.done
        )
        return f"success {ok}/{n} | {cats}"

    def eta_s(self) -> float | None:
        """Seconds left at this session's rate, or ``None`` before the first new episode."""
        if self.finished == 0:
            return None
        left = self.total - self.resumed - self.finished
        return (time.monotonic() - self._t0) / self.finished * left

    def close(self) -> None:
        """Close the bar (plain mode writes nothing more)."""
        if self._bar is not None:
            self._bar.close()
