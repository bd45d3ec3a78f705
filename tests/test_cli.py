"""The command line: exit statuses and one-line errors, never a traceback."""

from __future__ import annotations

import subprocess
import sys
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
