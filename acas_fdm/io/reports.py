"""Report files, written as the run goes (``reports/<scenario>/`` or ``--out DIR``).

- ``trajectory.csv``: a row per aircraft per cycle, flushed every cycle;
- ``events.csv``: a row per event (``los``, ``protection``, ``nmac``), appended as each
  closes; events still open at the end have ``closed = 0``;
- ``pairs.csv``, ``summary.csv``, ``run.csv``: written at the end, or when the run is
  interrupted, with ``status = incomplete``.
Numbers use fixed formats, so the same scenario and seed give byte-identical files.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

TRAJECTORY_COLUMNS = [
    "time_s",
    "aircraft",
    "x_nm",
    "y_nm",
    "alt_ft",
    "lat_deg",
    "lon_deg",
    "heading_deg",
    "ground_speed_kt",
    "vertical_speed_fpm",
    "bank_deg",
    "cmd_east_mps2",
    "cmd_north_mps2",
    "cmd_up_mps2",
    "avoid_east_mps2",
    "avoid_north_mps2",
    "avoid_up_mps2",
    "bank_cmd_deg",
    "vs_cmd_fpm",
    "speed_cmd_kt",
    "threat_mps2",
    "mode",
    "waypoint",
]
EXTRA_COLUMNS = ["pitch_deg", "load_factor", "cas_kt", "mach", "throttle", "sideslip_deg"]
EVENT_COLUMNS = [
    "start_s",
    "end_s",
    "pair",
    "aircraft_1",
    "aircraft_2",
    "kind",
    "min_h_nm",
    "min_v_ft",
    "closed",
]


def fmt(x: Any, digits: int = 3) -> str:
    """Fixed-format number (empty for NaN, 'inf' for infinities)."""
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        return "1" if x else "0"
    if isinstance(x, int):
        return str(x)
    v = float(x)
    if math.isnan(v):
        return ""
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    s = f"{v:.{digits}f}"
    return "0." + "0" * digits if s == "-0." + "0" * digits else s


class ReportWriter:
    def __init__(self, out_dir: Path, extra_columns: Sequence[str]) -> None:
        self.out_dir = out_dir
        out_dir.mkdir(parents=True, exist_ok=True)
        stale = ("pairs.csv", "summary.csv", "run.csv", "tracks.png", "separation.png")
        for name in (*stale, "replay.acmi", "tracks.kml"):  # of an earlier run here
            (out_dir / name).unlink(missing_ok=True)
        self.columns = TRAJECTORY_COLUMNS + list(extra_columns)
        self._traj: IO[str] = (out_dir / "trajectory.csv").open("w", newline="")
        self._traj_w = csv.writer(self._traj, lineterminator="\n")
        self._traj_w.writerow(self.columns)
        self._events: IO[str] = (out_dir / "events.csv").open("w", newline="")
        self._events_w = csv.writer(self._events, lineterminator="\n")
        self._events_w.writerow(EVENT_COLUMNS)
        self._traj.flush()
        self._events.flush()

    def trajectory_rows(self, rows: list[list[str]]) -> None:
        self._traj_w.writerows(rows)
        self._traj.flush()

    def event_rows(self, rows: list[list[str]]) -> None:
        if rows:
            self._events_w.writerows(rows)
            self._events.flush()

    def table(self, name: str, columns: Sequence[str], rows: list[list[str]]) -> None:
        path = self.out_dir / name
        tmp = path.with_suffix(".tmp")
        with tmp.open("w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(columns)
            w.writerows(rows)
        tmp.replace(path)

    def close(self) -> None:
        self._traj.close()
        self._events.close()
