"""The command line: exit statuses and one-line errors, never a traceback."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acas_fdm.cli import main

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
HEADON = (SCENARIOS / "headon.toml").read_text()


def _one_line_error(capsys: pytest.CaptureFixture[str], *needles: str) -> None:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    for n in needles:
        assert n in err, err


@pytest.mark.parametrize(
    ("mutation", "needles"),
    [
        (lambda t: t.replace('name = "headon"', 'name = "headon"\nbogus_key = 1'), ["bogus_key"]),
        (lambda t: t.replace("duration_s = 720.0", "duration_s = = 720"), ["syntax"]),
        (lambda t: t.replace("speed_kt = 450.0", "speed_kt = -450.0", 1), ["aircraft[0].speed_kt"]),
        (lambda t: t.replace('type = "A320"', 'type = "A999"', 1), ["A999", "A320"]),
        (lambda t: t.replace("alt_ft = 33000.0", "alt_ft = 70000.0", 1), ["aircraft[0].alt_ft"]),
        (lambda t: t.replace('id = "AC2"', 'id = "AC1"'), ["AC1"]),
    ],
)
def test_bad_scenarios_exit_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], mutation: object, needles: list[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(mutation(HEADON))  # type: ignore[operator]
    assert main(["fly", str(bad), "--model", "pointmass", "--out", str(tmp_path / "o")]) == 2
    _one_line_error(capsys, str(bad), *needles)
    assert main(["validate", str(bad)]) == 2


def test_missing_file_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fly", str(tmp_path / "nope.toml")]) == 2
    _one_line_error(capsys, "nope.toml", "no such file")


def test_validate_every_shipped_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    files = [str(p) for p in sorted(SCENARIOS.glob("*.toml")) if "[sweep]" not in p.read_text()]
    assert main(["validate", *files]) == 0
    assert capsys.readouterr().out.count(": ok:") == len(files)


def test_fly_pointmass_writes_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["fly", str(SCENARIOS / "headon.toml"), "--model", "pointmass", "--out",
               str(tmp_path), "--plot"])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert "losses of separation: 0 pair(s)" in out
    for name in ("trajectory.csv", "events.csv", "pairs.csv", "summary.csv", "tracks.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_none_resolver_loses_separation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["fly", str(SCENARIOS / "headon.toml"), "--model", "pointmass", "--resolver",
               "none", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 0
    assert "losses of separation: 1 pair(s)" in capsys.readouterr().out


def test_real_process_bad_input_has_no_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(HEADON.replace("speed_kt = 450.0", "speed_kt = -1.0", 1))
    p = subprocess.run(
        [sys.executable, "-m", "acas_fdm.cli", "fly", str(bad)], capture_output=True, text=True
    )
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and p.stderr.count("\n") == 1


def _started(path: Path, lines: int, proc: subprocess.Popen[str], timeout_s: float) -> None:
    """Wait until ``path`` has ``lines`` lines (the run is under way)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and path.read_text().count("\n") >= lines:
            return
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {lines} lines (exit {proc.poll()})")


@pytest.mark.parametrize(
    "extra",
    [
        ["--model", "pointmass"],
        pytest.param(["--model", "jsbsim", "--workers", "2"], marks=pytest.mark.jsbsim),
    ],
)
def test_sigterm_stops_fly_like_ctrl_c(tmp_path: Path, extra: list[str]) -> None:
    """SIGTERM (a batch scheduler, ``timeout``): one line on stderr, exit 128 + 15, the
    reports valid and marked incomplete; no traceback, no worker left behind."""
    long = tmp_path / "long.toml"
    long.write_text(HEADON.replace("duration_s = 720.0", "duration_s = 100000.0"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(long), "--out", str(out), *extra]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _started(out / "trajectory.csv", 20, proc, 120.0)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and err.count("\n") == 1 and "incomplete" in err, err
    run_info = dict(csv.reader((out / "run.csv").open()))
    assert run_info["status"] == "incomplete"
    with (out / "summary.csv").open() as f:
        assert {r["status"] for r in csv.DictReader(f)} == {"incomplete"}
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    assert all(len(r) == len(rows[0]) for r in rows)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sigterm_stops_sweep_like_ctrl_c(tmp_path: Path, workers: str) -> None:
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(
        f'[sweep]\nname = "s"\nbase = "{(SCENARIOS / "convergence-8.toml").as_posix()}"\n'
        'seeds = 40\nmodels = "pointmass"\n[sweep.vary]\n"generator.n" = [2, 4]\n'
    )
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "acas_fdm.cli", "sweep", str(sweep_file), "--out", str(out),
           "--workers", workers, "--batch", "1", "--quiet"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _started(out / "runs.csv", 3, proc, 120.0)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and err.count("\n") == 1 and "resume" in err, err
