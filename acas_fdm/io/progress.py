"""Progress bars on stderr (tqdm) for ``fly`` and ``sweep``.

``fly``: simulated time against the run's duration, simulated seconds per wall second, the
pairs that lost separation so far; on a terminal only (nothing in a pipe, a file or a batch
log, nor with ``--quiet``).

``sweep``: runs done against the runs to do, runs per second, elapsed time, ETA and the
failed runs; on a terminal a live bar, elsewhere (a batch job's log) the same line once per
5 % of the runs, so that a log shows how far a sweep got.
"""

from __future__ import annotations

import shutil
import time
from types import TracebackType
from typing import TextIO

from tqdm import tqdm

FLY_FORMAT = (
    "{desc} {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} sim-s "
    "[{elapsed}<{remaining}, {rate_fmt}]{postfix}"
)
SWEEP_FORMAT = (
    "{desc} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}]"
    "{postfix}"
)


def _size() -> dict[str, int]:
    """The terminal's size for tqdm; 100 x 24 when it reports none (a pseudo-terminal of
    size 0, where tqdm would print nothing)."""
    size = shutil.get_terminal_size((100, 24))
    return {"ncols": size.columns or 100, "nrows": size.lines or 24}


class _UnmonitoredBar(tqdm):
    """A tqdm bar without tqdm's monitor thread (started by the first bar, even a disabled
    one). A fly bar is updated every cycle, so it has nothing to watch; and with another
    thread running, ``--workers`` would spawn its JSBSim workers instead of forking them
    (:func:`acas_fdm.dynamics.jsbsim_workers.start_method`), ~0.3 s more start-up."""

    monitor_interval = 0


class FlyProgress:
    """The ``progress`` callback of :func:`acas_fdm.simulation.run`: ``(t_s, duration_s,
    los_pairs)`` each cycle. A context manager: the bar closes on leaving (also when the run
    is interrupted). Disabled, it does nothing."""

    def __init__(self, name: str, duration_s: float, stream: TextIO, *, enabled: bool) -> None:
        self.enabled = enabled
        self._los = -1
        self.bar = _UnmonitoredBar(
            total=duration_s,
            desc=name,
            unit="sim-s",
            file=stream,
            disable=not enabled,
            bar_format=FLY_FORMAT,
            **_size(),
            leave=True,
        )

    def __call__(self, t_s: float, duration_s: float, los_pairs: int) -> None:
        if not self.enabled:
            return
        if los_pairs != self._los:
            self._los = los_pairs
            self.bar.set_postfix_str(f"LoS {los_pairs}", refresh=False)
        self.bar.update(t_s - self.bar.n)

    def __enter__(self) -> FlyProgress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.bar.close()


class RunsProgress:
    """Runs done in a sweep (:data:`SWEEP_FORMAT`); ``stream`` None: silent."""

    def __init__(self, label: str, total: int, stream: TextIO | None) -> None:
        self.label = label
        self.total = total
        self.stream = stream
        self.done = 0
        self.failed = 0
        self.tty = bool(stream is not None and stream.isatty())
        self.t0_s = time.perf_counter()
        self._last_step = -1
        self.bar = tqdm(
            total=total,
            desc=label,
            unit="run",
            file=stream,
            disable=not self.tty,
            bar_format=SWEEP_FORMAT,
            **_size(),
        )

    def line(self) -> str:
        """The bar as one line (what the log gets)."""
        return tqdm.format_meter(
            self.done,
            self.total,
            time.perf_counter() - self.t0_s,
            ncols=100,
            prefix=self.label,
            ascii=True,  # a log file: '#' for the bar
            unit="run",
            bar_format=SWEEP_FORMAT,
            postfix=self._postfix(),
        )

    def _postfix(self) -> str | None:
        return f"{self.failed} failed" if self.failed else None

    def update(self, failed: bool = False) -> None:
        self.done += 1
        self.failed += failed
        if self.stream is None:
            return
        if self.tty:
            if failed:
                self.bar.set_postfix_str(self._postfix() or "", refresh=False)
            self.bar.update(1)
            return
        step = self.done * 20 // max(self.total, 1)
        if step != self._last_step or self.done == self.total:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._last_step = step

    def close(self) -> None:
        self.bar.close()
