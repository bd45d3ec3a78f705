"""Outputs that scale: ``[output] trajectory_every_s`` (decimated trajectory rows, every
cycle still monitored) and ``--format parquet`` (typed columns, the CSV's numbers, row
groups, readable after an interrupted run, byte-identical for the same seed). Flown on a
small traffic-generator scenario (50 aircraft, 120 s, point mass)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from acas_fdm.cli import main
from acas_fdm.io import load_scenario
from acas_fdm.io.reports import (
    EVENT_COLUMNS,
    TRAJECTORY_COLUMNS,
    ReportWriter,
    fmt,
    fmt_column,
    read_table,
)
from acas_fdm.scenario import OutputOptions, ReportFormat
from acas_fdm.simulation import run

N = 50
DURATION_S = 120.0


def _scenario_text(output: str = "", n: int = N, cycle_s: float = 1.0) -> str:
    return (
        f'duration_s = {DURATION_S}\ncycle_s = {cycle_s}\nseed = 5\nmodel = "pointmass"\n\n'
        "[logic]\nrange_nm = 40.0\n\n"
        f'[generator]\nkind = "traffic"\nn = {n}\narea_per_aircraft_nm2 = 400.0\n'
        'types = ["A320", "737"]\npassive_fraction = 0.2\nlevels = "random"\n'
        "fl_min = 330\nfl_max = 340\nmin_start_separation_nm = 8.0\n"
        + (f"\n[output]\n{output}\n" if output else "")
    )


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same traffic flown every cycle (csv), decimated (csv) and in Parquet, twice."""
    root = tmp_path_factory.mktemp("outputs")
    src = root / "traffic-small.toml"
    src.write_text(_scenario_text())
    every = root / "traffic-every10.toml"
    every.write_text(_scenario_text("trajectory_every_s = 10.0"))
    out = {name: root / name for name in ("full", "every10", "parquet", "parquet2", "pq10")}
    q = ["--quiet"]
    assert main(["fly", str(src), "--out", str(out["full"]), *q]) in (0, 1)
    assert main(["fly", str(every), "--out", str(out["every10"]), *q]) in (0, 1)
    for name in ("parquet", "parquet2"):
        assert main(["fly", str(src), "--out", str(out[name]), "--format", "parquet", *q]) in (
            0,
            1,
        )
    assert main(["fly", str(every), "--out", str(out["pq10"]), "--format", "parquet", *q]) in (
        0,
        1,
    )
    return out


def test_small_traffic_flies_to_the_end(flown: dict[str, Path]) -> None:
    summary = pd.read_csv(flown["full"] / "summary.csv")
    assert len(summary) == N
    assert (summary["equipage"] == "passive").sum() == 10
    run_csv = pd.read_csv(flown["full"] / "run.csv").set_index("key")["value"]
    assert run_csv["status"] == "complete"


def test_decimation_writes_every_kth_cycle(flown: dict[str, Path]) -> None:
    full = pd.read_csv(flown["full"] / "trajectory.csv", dtype=str, keep_default_na=False)
    dec = pd.read_csv(flown["every10"] / "trajectory.csv", dtype=str, keep_default_na=False)
    cycles = int(DURATION_S) + 1  # t = 0, 1, ..., 120
    assert len(full) == N * cycles
    assert len(dec) == N * (int(DURATION_S) // 10 + 1)  # t = 0, 10, ..., 120
    times = sorted({float(t) for t in dec["time_s"]})
    assert times == [10.0 * k for k in range(13)]
    # The rows written are the full run's rows at those times, character for character.
    kept = full[full["time_s"].astype(float).isin(times)].reset_index(drop=True)
    pd.testing.assert_frame_equal(kept, dec)


def test_decimation_leaves_monitor_and_summaries_unchanged(flown: dict[str, Path]) -> None:
    for name in ("events.csv", "pairs.csv", "summary.csv"):
        a = (flown["full"] / name).read_bytes()
        b = (flown["every10"] / name).read_bytes()
        assert a == b, name


def test_parquet_holds_the_csv_content(flown: dict[str, Path]) -> None:
    pq_dir = flown["parquet"]
    assert not (pq_dir / "trajectory.csv").exists() and not (pq_dir / "events.csv").exists()
    csv_t = pd.read_csv(flown["full"] / "trajectory.csv")
    par_t = pd.read_parquet(pq_dir / "trajectory.parquet")
    assert list(par_t.columns) == list(csv_t.columns)
    assert str(par_t["waypoint"].dtype) == "int64" and str(par_t["x_nm"].dtype) == "float64"
    pd.testing.assert_frame_equal(par_t, csv_t, check_dtype=False, check_exact=True)
    csv_e = pd.read_csv(flown["full"] / "events.csv")
    par_e = pd.read_parquet(pq_dir / "events.parquet")
    assert list(par_e.columns) == EVENT_COLUMNS
    pd.testing.assert_frame_equal(par_e, csv_e, check_dtype=False, check_exact=True)
    for name in ("pairs.csv", "summary.csv"):  # the end-of-run tables stay CSV, the same
        assert (pq_dir / name).read_bytes() == (flown["full"] / name).read_bytes()
    # read_table finds either format.
    pd.testing.assert_frame_equal(read_table(pq_dir, "trajectory"), par_t)


def test_parquet_decimated_matches_csv_decimated(flown: dict[str, Path]) -> None:
    csv_t = pd.read_csv(flown["every10"] / "trajectory.csv")
    par_t = pd.read_parquet(flown["pq10"] / "trajectory.parquet")
    pd.testing.assert_frame_equal(par_t, csv_t, check_dtype=False, check_exact=True)


def test_parquet_is_byte_identical_for_the_same_seed(flown: dict[str, Path]) -> None:
    for name in ("trajectory.parquet", "events.parquet", "pairs.csv", "summary.csv"):
        assert (flown["parquet"] / name).read_bytes() == (flown["parquet2"] / name).read_bytes()


def test_csv_is_byte_identical_for_the_same_seed(tmp_path: Path, flown: dict[str, Path]) -> None:
    src = tmp_path / "again.toml"
    src.write_text(_scenario_text("trajectory_every_s = 10.0"))
    main(["fly", str(src), "--out", str(tmp_path / "o"), "--quiet"])
    for name in ("trajectory.csv", "events.csv", "pairs.csv", "summary.csv"):
        assert (tmp_path / "o" / name).read_bytes() == (flown["every10"] / name).read_bytes()


def test_parquet_written_in_row_groups(tmp_path: Path) -> None:
    w = ReportWriter(
        tmp_path, [], OutputOptions(format=ReportFormat.PARQUET), 1.0, row_group_rows=100
    )
    row = ["0.0", "AC1", *["1.5"] * 19, "none", "2"]
    assert len(row) == len(TRAJECTORY_COLUMNS)
    for k in range(10):
        w.trajectory_rows([[f"{k:.1f}", f"AC{i}", *row[2:]] for i in range(30)])
    w.event_rows([["1.0", "", "AC1-AC2", "AC1", "AC2", "los", "3.5", "inf", "0"]])
    w.close()
    w.close()  # twice is harmless
    f = pq.ParquetFile(tmp_path / "trajectory.parquet")
    assert f.metadata.num_rows == 300
    assert f.num_row_groups == 3  # 120, 120, 60 rows: whole cycles of 30
    ev = pd.read_parquet(tmp_path / "events.parquet")
    assert ev["end_s"].isna().all() and ev["min_v_ft"].iloc[0] == float("inf")
    assert ev["closed"].tolist() == [0]


def test_interrupted_parquet_run_is_readable(tmp_path: Path) -> None:
    src = tmp_path / "s.toml"
    src.write_text(_scenario_text('format = "parquet"', n=20))
    s = load_scenario(src)

    def stop(t_s: float, duration_s: float, los: int) -> None:
        if t_s >= 30.0:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(s, out_dir=tmp_path / "o", progress=stop)
    traj = pd.read_parquet(tmp_path / "o" / "trajectory.parquet")
    assert traj["time_s"].max() == 30.0 and len(traj) == 20 * 31
    run_csv = pd.read_csv(tmp_path / "o" / "run.csv").set_index("key")["value"]
    assert run_csv["status"] == "incomplete"


def test_format_from_the_scenario_and_the_flag_overrides(tmp_path: Path) -> None:
    src = tmp_path / "s.toml"
    src.write_text(_scenario_text('format = "parquet"\ntrajectory_every_s = 60.0', n=4))
    assert main(["fly", str(src), "--out", str(tmp_path / "a"), "--quiet"]) in (0, 1)
    assert (tmp_path / "a" / "trajectory.parquet").is_file()
    assert len(pd.read_parquet(tmp_path / "a" / "trajectory.parquet")) == 4 * 3
    assert main(["fly", str(src), "--out", str(tmp_path / "a"), "--format", "csv", "--quiet"]) in (
        0,
        1,
    )
    assert (tmp_path / "a" / "trajectory.csv").is_file()
    assert not (tmp_path / "a" / "trajectory.parquet").exists()  # the stale one is removed


def test_output_round_trips_through_dump(tmp_path: Path) -> None:
    src = tmp_path / "s.toml"
    src.write_text(_scenario_text('format = "parquet"\ntrajectory_every_s = 30.0', n=4))
    assert main(["validate", str(src), "--dump", str(tmp_path / "d.toml")]) == 0
    s = load_scenario(tmp_path / "d.toml")
    assert s.output == OutputOptions(trajectory_every_s=30.0, format=ReportFormat.PARQUET)
    assert load_scenario(src).output == s.output


def _one_line(capsys: pytest.CaptureFixture[str], *needles: str) -> None:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err


@pytest.mark.parametrize(
    ("output", "cycle_s", "needles"),
    [
        ("trajectory_every_s = 2.5", 1.0, ["output.trajectory_every_s", "multiple of cycle_s"]),
        ("trajectory_every_s = 5.0", 10.0, ["output.trajectory_every_s", "multiple", "10 s"]),
        ("trajectory_every_s = 0.0", 1.0, ["output.trajectory_every_s", "> 0"]),
        ('trajectory_every_s = "10"', 1.0, ["output.trajectory_every_s"]),
        ('format = "hdf5"', 1.0, ["output.format", "parquet"]),
        ("bogus = 1", 1.0, ["output.bogus", "unknown key"]),
    ],
)
def test_bad_output_keys_exit_2(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    output: str,
    cycle_s: float,
    needles: list[str],
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(_scenario_text(output, n=4, cycle_s=cycle_s))
    assert main(["validate", str(bad)]) == 2
    _one_line(capsys, str(bad), *needles)
    assert main(["fly", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    _one_line(capsys, str(bad), *needles)


def test_parquet_with_replays_is_a_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = tmp_path / "s.toml"
    src.write_text(_scenario_text(n=4))
    args = ["fly", str(src), "--out", str(tmp_path / "o"), "--format", "parquet", "--acmi"]
    assert main(args) == 2
    _one_line(capsys, "--acmi", "parquet")


def test_fmt_column_is_fmt_elementwise() -> None:
    rng = np.random.default_rng(0)
    values = rng.normal(size=20_000) * 10.0 ** rng.integers(-9, 7, 20_000)
    values[:8] = [0.0, -0.0, -1e-12, math.nan, math.inf, -math.inf, 0.0005, -0.0005]
    for digits in (0, 1, 2, 3, 4, 6, 7):
        assert fmt_column(values, digits) == [fmt(v, digits) for v in values]


def test_parquet_floats_are_the_csv_strings_parsed(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    values = rng.normal(size=3000) * 10.0 ** rng.integers(-6, 6, 3000)
    values[::7] = math.nan
    cells = fmt_column(values, 6)
    w = ReportWriter(tmp_path, [], OutputOptions(format=ReportFormat.PARQUET), 1.0)
    row = ["0.0", "AC1", *["0.0"] * 19, "none", "0"]
    w.trajectory_rows([[*row[:2], c, *row[3:]] for c in cells])
    w.close()
    got = pq.read_table(tmp_path / "trajectory.parquet").column("x_nm").to_numpy()
    want = np.array([float(c) if c else math.nan for c in cells])
    assert np.array_equal(got.view(np.int64), want.view(np.int64))  # bit for bit, NaN too
