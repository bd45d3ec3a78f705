"""Report files, written as the run goes (``reports/<scenario>/`` or ``--out DIR``).

- ``trajectory.csv``: a row per aircraft per cycle, flushed every cycle; with ``[output]
  trajectory_every_s`` only every k-th cycle (t = 0, k dt, 2 k dt, ...);
- ``events.csv``: a row per event (``los``, ``protection``, ``nmac``), appended as each
  closes; events still open at the end have ``closed = 0``;
- ``pairs.csv``, ``summary.csv``, ``run.csv``: written at the end, or when the run is
  interrupted, with ``status = incomplete``.
Numbers use fixed formats, so the same scenario and seed give byte-identical files.

With ``format = "parquet"`` (``fly --format parquet``) the trajectory and the events go to
``trajectory.parquet`` and ``events.parquet`` instead (zstd, typed columns: the names
above, strings for ids, modes and kinds, int64 for ``waypoint`` and ``closed``, float64
for the rest, NaN where the CSV cell is empty). They hold the very numbers of the CSV files
(the same rounding), written a row group (about ``PARQUET_ROW_GROUP_ROWS`` rows, whole
cycles) at a time as the run goes, so memory stays bounded; the file's footer is written
when the writer closes, which an interrupted run (Ctrl-C, SIGTERM) does too, so its file
is readable; a killed one (SIGKILL) leaves none. Byte-identical for the same seed and
pyarrow version.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from acas_fdm.scenario import OutputOptions, ReportFormat

if TYPE_CHECKING:
    import pandas as pd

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


# Columns that are not float64 in the Parquet files.
STRING_COLUMNS = frozenset({"aircraft", "mode", "pair", "aircraft_1", "aircraft_2", "kind"})
INT_COLUMNS = frozenset({"waypoint", "closed"})
PARQUET_ROW_GROUP_ROWS = 100_000
PARQUET_COMPRESSION = "zstd"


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


def fmt_column(values: Any, digits: int = 3) -> list[str]:
    """:func:`fmt` of every element of a float array, at once (the same strings)."""
    out = list(map(f"%.{digits}f".__mod__, np.asarray(values, dtype=float).tolist()))
    neg_zero, zero = "-0." + "0" * digits, "0." + "0" * digits  # as fmt (never at 0 digits)
    return ["" if x == "nan" else zero if x == neg_zero else x for x in out]


class _CsvTable:
    """A CSV file written row by row, flushed after each call."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self._file: IO[str] = path.open("w", newline="")
        self._w = csv.writer(self._file, lineterminator="\n")
        self._w.writerow(columns)
        self._file.flush()

    def rows(self, rows: list[list[str]]) -> None:
        self._w.writerows(rows)
        self._file.flush()

    def close(self) -> None:
        self._file.close()


class _ParquetTable:
    """A Parquet file fed the same formatted rows as the CSV one, written by row groups."""

    def __init__(self, path: Path, columns: Sequence[str], row_group_rows: int) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        self._pa = pa
        self.columns = list(columns)
        self.schema = pa.schema([(c, _arrow_type(pa, c)) for c in self.columns])
        self._writer = pq.ParquetWriter(
            path, self.schema, compression=PARQUET_COMPRESSION, write_statistics=True
        )
        self._row_group_rows = row_group_rows
        self._pending: list[Any] = []  # record batches not yet written
        self._pending_rows = 0
        self._closed = False

    def rows(self, rows: list[list[str]]) -> None:
        if not rows:
            return
        import pyarrow.compute as pc

        pa = self._pa
        arrays = []
        for j, (name, typ) in enumerate(zip(self.schema.names, self.schema.types, strict=True)):
            cells = [r[j] for r in rows]
            if name in STRING_COLUMNS:
                arrays.append(pa.array(cells, type=typ))
            elif name in INT_COLUMNS:
                arrays.append(pa.array([int(x) for x in cells], type=typ))
            else:  # Arrow's parser rounds as float() does (tested bit for bit)
                text = pa.array(cells, type=pa.string())
                blank = pc.equal(text, "")
                text = pc.if_else(blank, pa.scalar(None, pa.string()), text)
                arrays.append(pc.fill_null(pc.cast(text, typ), math.nan))
        self._pending.append(pa.RecordBatch.from_arrays(arrays, schema=self.schema))
        self._pending_rows += len(rows)
        if self._pending_rows >= self._row_group_rows:
            self._flush()

    def _flush(self) -> None:
        if self._pending:
            table = self._pa.Table.from_batches(self._pending, schema=self.schema)
            self._writer.write_table(table, row_group_size=max(len(table), 1))
        self._pending, self._pending_rows = [], 0

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._flush()
        finally:
            self._writer.close()


def _arrow_type(pa: Any, column: str) -> Any:
    if column in STRING_COLUMNS:
        return pa.string()
    if column in INT_COLUMNS:
        return pa.int64()
    return pa.float64()


def read_table(run_dir: Path, stem: str) -> pd.DataFrame:
    """``<stem>.parquet`` of a run folder if there, else ``<stem>.csv``, as a DataFrame."""
    import pandas as pd

    parquet = run_dir / f"{stem}.parquet"
    if parquet.is_file():
        return pd.read_parquet(parquet)
    return pd.read_csv(run_dir / f"{stem}.csv")


class ReportWriter:
    """The report files of one run; ``output`` says which trajectory cycles and which
    format (``cycle_s``: the run's cycle, to turn ``trajectory_every_s`` into cycles)."""

    def __init__(
        self,
        out_dir: Path,
        extra_columns: Sequence[str],
        output: OutputOptions | None = None,
        cycle_s: float = 1.0,
        row_group_rows: int = PARQUET_ROW_GROUP_ROWS,
    ) -> None:
        output = output if output is not None else OutputOptions()
        self.out_dir = out_dir
        out_dir.mkdir(parents=True, exist_ok=True)
        parquet = output.format is ReportFormat.PARQUET
        ext, other = ("parquet", "csv") if parquet else ("csv", "parquet")
        stale: tuple[str, ...] = ("pairs.csv", "summary.csv", "run.csv", "tracks.png")
        stale += ("separation.png", f"trajectory.{other}", f"events.{other}")
        for name in (*stale, "replay.acmi", "tracks.kml"):  # of an earlier run here
            (out_dir / name).unlink(missing_ok=True)
        self.columns = TRAJECTORY_COLUMNS + list(extra_columns)
        every_s = output.trajectory_every_s
        self.trajectory_every = 1 if every_s is None else max(1, round(every_s / cycle_s))
        self._traj: _CsvTable | _ParquetTable
        self._events: _CsvTable | _ParquetTable
        if parquet:
            self._traj = _ParquetTable(out_dir / f"trajectory.{ext}", self.columns, row_group_rows)
            self._events = _ParquetTable(out_dir / f"events.{ext}", EVENT_COLUMNS, row_group_rows)
        else:
            self._traj = _CsvTable(out_dir / f"trajectory.{ext}", self.columns)
            self._events = _CsvTable(out_dir / f"events.{ext}", EVENT_COLUMNS)

    def records(self, cycle: int) -> bool:
        """Whether the trajectory of cycle number ``cycle`` (0 at t = 0) is written."""
        return cycle % self.trajectory_every == 0

    def trajectory_rows(self, rows: list[list[str]]) -> None:
        self._traj.rows(rows)

    def event_rows(self, rows: list[list[str]]) -> None:
        if rows:
            self._events.rows(rows)

    def table(self, name: str, columns: Sequence[str], rows: list[list[str]]) -> None:
        path = self.out_dir / name
        tmp = path.with_suffix(".tmp")
        with tmp.open("w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(columns)
            w.writerows(rows)
        tmp.replace(path)

    def close(self) -> None:
        try:
            self._traj.close()
        finally:
            self._events.close()
