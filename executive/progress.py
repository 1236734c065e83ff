"""A sweep's progress on the terminal: a live bar (tqdm) on a terminal, else a line per episode."""

from __future__ import annotations

import sys
from collections import Counter
from typing import TextIO

from tqdm import tqdm

from .episode import EpisodeOutcome


class SweepProgress:
    """Counts episodes as they end; ``done`` episodes had ended before this sweep began (resumed)."""

    def __init__(self, total: int, done: int = 0, stream: TextIO = sys.stderr) -> None:
        self.stream = stream
        self.counts: Counter[str] = Counter()
        self.total, self.done = total, done
        self.bar = tqdm(total=total, initial=done, unit="episode", dynamic_ncols=True, file=stream,
                        desc="sweep") if stream.isatty() else None
        self._show()

    def _tally(self) -> str:
        return ", ".join(f"{n} {state}" for state, n in sorted(self.counts.items())) or "none ended yet"

    def _show(self) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(self._tally())

    def began(self, seeds: int, slots: int, where: str, start_seconds: float) -> None:
        """The workers are there: ``seeds`` to run, ``slots`` at once."""
        text = f"sweep: {seeds} seeds to run, {slots} at once on {where} (Ray started in {start_seconds:.1f} s)"
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def ended(self, outcome: EpisodeOutcome) -> None:
        self.counts[outcome.status] += 1
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
            self._show()
            return
        summary = outcome.summary
        how = f"{summary['replans']} replans, {summary['wall_seconds']:.1f} s" if summary else outcome.error
        print(f"[{self.done}/{self.total}] seed {outcome.seed}: {outcome.status} ({how}); {self._tally()}",
              file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
