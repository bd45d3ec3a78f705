"""Progress bars: ``fly`` shows one on a terminal (a pseudo-terminal here) and nothing in a
pipe or with ``--quiet``; a sweep's bar writes a line per 5 % of the runs to a log."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from acas_fdm.io.progress import RunsProgress

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _short(tmp_path: Path) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(
        (SCENARIOS / "headon.toml").read_text().replace("duration_s = 720.0", "duration_s = 300.0")
    )
    return path


def _fly_cmd(tmp_path: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "acas_fdm.cli", "fly", str(_short(tmp_path)), "--model",
            "pointmass", "--resolver", "none", "--out", str(tmp_path / "out"), *extra]  # fmt: skip


def _on_pty(cmd: list[str]) -> tuple[int, str]:
    """Run ``cmd`` with stdout and stderr on a pseudo-terminal (size unset: 0 x 0)."""
    main_fd, sub_fd = os.openpty()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=sub_fd, stderr=sub_fd)
    os.close(sub_fd)
    chunks = []
    while True:
        try:
            data = os.read(main_fd, 65536)
        except OSError:  # EIO: the other side closed
            break
        if not data:
            break
        chunks.append(data)
    os.close(main_fd)
    return proc.wait(timeout=120), b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="pseudo-terminal")
def test_fly_bar_on_a_terminal(tmp_path: Path) -> None:
    rc, out = _on_pty(_fly_cmd(tmp_path))
    assert rc == 0, out
    last = [line for line in out.split("\r") if "sim-s" in line][-1]
    assert "300/300 sim-s" in last and "sim-s/s" in last and "LoS 1" in last, last
    assert "100%" in last
    assert "losses of separation: 1 pair(s)" in out  # the summary follows


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="pseudo-terminal")
def test_fly_quiet_on_a_terminal_has_no_bar(tmp_path: Path) -> None:
    rc, out = _on_pty(_fly_cmd(tmp_path, "--quiet"))
    assert rc == 0 and out.strip() == "", out


def test_fly_in_a_pipe_has_no_bar(tmp_path: Path) -> None:
    p = subprocess.run(_fly_cmd(tmp_path), capture_output=True, text=True)
    assert p.returncode == 0
    assert p.stderr == "" and "sim-s" not in p.stdout
    assert "losses of separation: 1 pair(s)" in p.stdout


def test_sweep_progress_in_a_log() -> None:
    log = io.StringIO()
    bar = RunsProgress("grid", 40, log)
    for k in range(40):
        bar.update(failed=k == 3)
    bar.close()
    lines = log.getvalue().splitlines()
    assert len(lines) == 21  # the first run, then one per 5 %
    assert lines[-1].startswith("grid 100%|") and "40/40" in lines[-1]
    assert "run/s" in lines[-1] and "1 failed" in lines[-1] and "\r" not in log.getvalue()
    silent = RunsProgress("grid", 3, None)
    silent.update()
    assert silent.done == 1
