"""Sweeps: sweep-file validation, the grid, resume after a kill, the Dask path, failed runs."""

from __future__ import annotations

import argparse
import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from acas_fdm import sweep
from acas_fdm.errors import InputError
from acas_fdm.io.sweep_file import load_sweep, parse_sweep

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "scenarios" / "convergence-8.toml"

SMALL = f"""
[sweep]
name = "small"
base = "{BASE.as_posix()}"
seeds = 2
models = "pointmass"

[sweep.vary]
"generator.n" = [2, 4]
"logic.range_nm" = {{ start = 20, stop = 40, step = 20 }}
"""


def _write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _without_wall(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


# --- validation ---------------------------------------------------------------------------


def test_shipped_sweeps_load() -> None:
    fig11 = load_sweep(ROOT / "scenarios" / "figure11.toml")
    assert [p.column for p in fig11.params] == ["n", "range_nm"]
    assert fig11.params[1].values == tuple(range(0, 61, 2))
    assert [c for c, _ in fig11.configs] == ["faithful", "best"]
    assert len(fig11.tasks()) == 2 * 4 * 31 * 10
    jsb = load_sweep(ROOT / "scenarios" / "figure11-jsbsim.toml")
    assert jsb.models == ("jsbsim",)


def test_grid_order_and_keys() -> None:
    spec = parse_sweep(
        {
            "sweep": {
                "base": BASE.name,
                "seeds": [3, 5],
                "vary": {"logic": {"range_nm": {"start": 0.0, "stop": 0.3, "step": 0.1}}},
                "configs": {"a": {}, "b": {"eta_d_mps2": 2.0}},
            }
        },
        ROOT / "scenarios" / "x.toml",
    )
    assert spec.params[0].values == (0.0, 0.1, 0.2, 0.3)  # no 0.30000000000000004
    tasks = spec.tasks()
    assert len(tasks) == 2 * 4 * 2
    assert tasks[0].key == "a/pointmass/sff/range_nm=0.0/seed=3"
    assert len({t.key for t in tasks}) == len(tasks)
    assert tasks[-1].document["logic"]["eta_d_mps2"] == 2.0
    assert tasks[-1].document["seed"] == 5


@pytest.mark.parametrize(
    ("body", "key", "words"),
    [
        ('[sweep]\nbase = "nope.toml"', None, "no such file"),
        ("[sweep]\nseeds = 2", "sweep.base", "missing"),
        (f'[sweep]\nbase = "{BASE.as_posix()}"\nbogus = 1', "sweep.bogus", "unknown key"),
        (f'[sweep]\nbase = "{BASE.as_posix()}"\nseeds = 0', "sweep.seeds", "count"),
        (f'[sweep]\nbase = "{BASE.as_posix()}"\nseeds = [1, -1]', "sweep.seeds[1]", ">= 0"),
        (f'[sweep]\nbase = "{BASE.as_posix()}"\nmodels = ["fdm"]', "sweep.models[0]", "fdm"),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\nresolvers = "magic"',
            "sweep.resolvers[0]",
            "magic",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n"logic.rnage_nm" = [1]',
            'sweep.vary."logic.rnage_nm"',
            "unknown key path",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n"generator.n" = [2, 1]',
            'sweep.vary."generator.n"[1]',
            "generator.n",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n'
            '"logic.range_nm" = {start = 0, stop = 10}',
            'sweep.vary."logic.range_nm".step',
            "missing",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n'
            '"logic.range_nm" = {start = 0, stop = 10, step = -1}',
            'sweep.vary."logic.range_nm".step',
            "> 0",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n"logic.range_nm" = []',
            'sweep.vary."logic.range_nm"',
            "non-empty",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\nseed = [1, 2]',
            "sweep.vary.seed",
            "sweep.seeds",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.configs.x]\nthreshold_rule = "sometimes"',
            "sweep.configs.x.threshold_rule",
            "sometimes",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.configs.x]\nnot_a_key = 1',
            "sweep.configs.x.not_a_key",
            "unknown key",
        ),
        (
            f'[sweep]\nbase = "{BASE.as_posix()}"\n[sweep.vary]\n"logic.range_nm" = [1]\n'
            "[sweep.configs.x]\nrange_nm = 3",
            "sweep.configs.x.range_nm",
            "also varied",
        ),
        (
            f'name = "inline"\n[sweep]\nbase = "{BASE.as_posix()}"',
            "sweep.base",
            "inline",
        ),
    ],
)
def test_validation_errors(tmp_path: Path, body: str, key: str | None, words: str) -> None:
    path = _write(tmp_path, body)
    with pytest.raises(InputError) as err:
        load_sweep(path)
    exc = err.value
    assert exc.key == key, exc.line()
    assert words in exc.line()
    if key is not None:
        assert exc.file == str(path)


def test_inline_base_and_unquoted_dotted_keys(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        """
        name = "inline"
        duration_s = 600.0
        cycle_s = 10.0
        model = "pointmass"
        [generator]
        kind = "polygon"
        n = 4
        [sweep]
        seeds = 1
        [sweep.vary]
        generator.n = [2, 3]
        """,
    )
    spec = load_sweep(path)
    assert spec.name == "sweep"  # the file stem
    assert [(p.path, p.values) for p in spec.params] == [("generator.n", (2, 3))]
    assert spec.tasks()[1].document["generator"]["n"] == 3


def test_cli_arguments() -> None:
    parser = argparse.ArgumentParser()
    sweep.add_arguments(parser)
    args = parser.parse_args(["f.toml", "--out", "o", "--workers", "3", "--no-plot"])
    assert (args.file, args.out, args.workers, args.plot, args.scheduler) == (
        Path("f.toml"),
        Path("o"),
        3,
        False,
        None,
    )


# --- running ------------------------------------------------------------------------------


def test_small_sweep_rows_and_cells(tmp_path: Path) -> None:
    path = _write(tmp_path, SMALL)
    runs = sweep.run_sweep(path, out_dir=tmp_path / "out", workers=2, progress=False)
    assert len(runs) == 2 * 2 * 2
    assert (runs["status"] == "ok").all()
    assert runs["n"].dtype.kind == "i" and runs["range_nm"].dtype.kind == "i"
    rows = _rows(tmp_path / "out" / "runs.csv")
    assert [r["run_key"] for r in rows] == list(runs["run_key"])
    assert {(r["n"], r["range_nm"], r["seed"]) for r in rows} == {
        (n, r, s) for n in ("2", "4") for r in ("20", "40") for s in ("0", "1")
    }
    for col in ("conflicts", "los", "nmac", "min_sep_nm", "mean_deviation_pct", "not_reached"):
        assert all(r[col] != "" for r in rows)
    cells = _rows(tmp_path / "out" / "cells.csv")
    assert len(cells) == 4
    assert {"conflicts_mean", "conflicts_ci95", "los_mean", "mean_deviation_pct_ci95"} <= set(
        cells[0]
    )
    assert (tmp_path / "out" / "fig11-base.png").stat().st_size > 1000


def test_resume_after_truncation(tmp_path: Path) -> None:
    path = _write(tmp_path, SMALL)
    out = tmp_path / "out"
    sweep.run_sweep(path, out_dir=out, workers=1, progress=False, plot=False)
    runs_csv = out / "runs.csv"
    full = runs_csv.read_text().splitlines(keepends=True)
    # A sweep that died after three rows, in the middle of writing the fourth.
    runs_csv.write_text("".join(full[:4]) + full[4][:17])
    done: list[str] = []
    sweep.run_sweep(
        path,
        out_dir=out,
        workers=1,
        progress=False,
        plot=False,
        on_row=lambda r: done.append(r["run_key"]),
    )
    assert len(done) == 8 - 3
    rows = _rows(runs_csv)
    assert sorted(r["run_key"] for r in rows) == sorted({r["run_key"] for r in rows})
    assert _without_wall(rows) == _without_wall(list(csv.DictReader(full)))
    # Again: nothing left to do.
    done.clear()
    sweep.run_sweep(path, out_dir=out, progress=False, plot=False, on_row=lambda r: done.append(""))
    assert done == []


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("how", ["sigkill-group", "sigterm-parent"])
def test_killed_subprocess_resumes(tmp_path: Path, how: str) -> None:
    path = _write(tmp_path, SMALL.replace("seeds = 2", "seeds = 4"))
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = (
        "import sys; from acas_fdm.sweep import run_sweep; "
        f"run_sweep({str(path)!r}, out_dir={str(out)!r}, workers=2, progress=False)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True)
    runs_csv = out / "runs.csv"
    deadline = time.monotonic() + 30.0
    children: list[int] = []
    try:
        while time.monotonic() < deadline:
            if runs_csv.exists() and len(runs_csv.read_text().splitlines()) >= 4:
                break
            time.sleep(0.02)
        children = _children(proc.pid)
        if how == "sigkill-group":
            os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers die at once
        else:
            proc.send_signal(signal.SIGTERM)  # the sweep only: its workers must follow
    finally:
        proc.wait(timeout=10)
    deadline = time.monotonic() + 5.0
    while any(_alive(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert children and not any(_alive(c) for c in children)
    partial = len(_rows(runs_csv))
    assert 3 <= partial < 16
    sweep.run_sweep(path, out_dir=out, workers=2, progress=False, plot=False)
    keys = [r["run_key"] for r in _rows(runs_csv)]
    assert len(keys) == 16
    assert len(set(keys)) == 16


def test_failed_run_recorded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from acas_fdm import simulation
    from acas_fdm.dynamics.base import DynamicsError

    real_run = simulation.run_batch

    def flaky(scenarios: Any, **kwargs: Any) -> Any:
        # A batch with a failing run fails whole: its runs are flown again one by one.
        if any(sc.n == 4 and sc.seed == 1 for sc in scenarios):
            raise DynamicsError("cannot trim A320 at FL340, 420 kt")
        return real_run(scenarios, **kwargs)

    monkeypatch.setattr(simulation, "run_batch", flaky)
    path = _write(tmp_path, SMALL)
    runs = sweep.run_sweep(
        path, out_dir=tmp_path / "out", workers=1, progress=False, plot=False, batch=4
    )
    failed = runs[runs["status"] == "failed"]
    assert len(runs) == 8
    assert len(failed) == 2
    assert set(failed["n"].astype(int)) == {4}
    assert all(r == "DynamicsError: cannot trim A320 at FL340, 420 kt" for r in failed["reason"])
    assert (runs.loc[runs["status"] == "ok", "conflicts"] >= 0).all()
    cells = _rows(tmp_path / "out" / "cells.csv")
    assert sorted(c["failed"] for c in cells) == ["0", "0", "1", "1"]
    # --retry-failed runs them again (now they pass).
    monkeypatch.setattr(simulation, "run_batch", real_run)
    runs = sweep.run_sweep(
        path, out_dir=tmp_path / "out", workers=1, progress=False, plot=False, retry_failed=True
    )
    assert (runs["status"] == "ok").all() and len(runs) == 8


def test_impossible_scenario_fails_without_stopping(tmp_path: Path) -> None:
    # cycle_s > duration_s for one value only: that run fails at parse time in the worker.
    path = _write(
        tmp_path,
        f"""
        [sweep]
        base = "{BASE.as_posix()}"
        [sweep.vary]
        duration_s = [600.0, 5.0]
        """,
    )
    with pytest.raises(InputError):  # each value alone is checked up front
        load_sweep(path)


@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[str]:
    distributed = pytest.importorskip("dask.distributed")
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = str(ROOT) + (os.pathsep + old if old else "")
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old


def test_dask_same_rows_as_local(tmp_path: Path, dask_cluster: str) -> None:
    path = _write(tmp_path, SMALL)
    sweep.run_sweep(path, out_dir=tmp_path / "local", workers=2, progress=False, plot=False)
    sweep.run_sweep(
        path, out_dir=tmp_path / "dask", scheduler=dask_cluster, progress=False, plot=False
    )
    local = _rows(tmp_path / "local" / "runs.csv")
    dask = _rows(tmp_path / "dask" / "runs.csv")
    assert len(local) == 8
    assert _without_wall(dask) == _without_wall(local)
    assert (tmp_path / "dask" / "cells.csv").read_text() == (
        tmp_path / "local" / "cells.csv"
    ).read_text()


def test_a_traffic_sweep_runs_on_dask_unchanged(tmp_path: Path, dask_cluster: str) -> None:
    """Issue 12: generated traffic (sparse pairs from 24 aircraft) swept over seeds on Dask
    gives the local rows."""
    text = (ROOT / "scenarios" / "traffic-1000.toml").read_text()
    text = text.replace("duration_s = 3600.0", "duration_s = 60.0").replace("n = 1000", "n = 40")
    base = tmp_path / "traffic.toml"
    base.write_text(text)
    path = _write(
        tmp_path,
        f"""
        [sweep]
        name = "traffic"
        base = "{base.as_posix()}"
        seeds = 2
        models = "pointmass"

        [sweep.vary]
        "generator.n" = [30, 40]
        """,
    )
    sweep.run_sweep(path, out_dir=tmp_path / "local", workers=1, progress=False, plot=False)
    sweep.run_sweep(
        path, out_dir=tmp_path / "dask", scheduler=dask_cluster, progress=False, plot=False
    )
    local = _rows(tmp_path / "local" / "runs.csv")
    assert len(local) == 4 and all(r["status"] == "ok" for r in local)
    assert _without_wall(_rows(tmp_path / "dask" / "runs.csv")) == _without_wall(local)


def test_a_sigterm_while_a_run_is_parsed_stops_the_sweep(monkeypatch: pytest.MonkeyPatch) -> None:
    """The SIGTERM handler raises ``Interrupted`` wherever the main process is: while a
    run's scenario is being parsed it must stop the sweep, not be recorded as that run's
    failure (the sweep then went on and exited 0: a race seen once in tests/test_cli.py)."""
    from acas_fdm.io import scenario_file
    from acas_fdm.simulation import Interrupted

    spec = parse_sweep({"sweep": {"base": BASE.name, "seeds": 1}}, ROOT / "scenarios" / "x.toml")

    def interrupted(*args: Any, **kwargs: Any) -> Any:
        raise Interrupted(signal.SIGTERM)

    monkeypatch.setattr(scenario_file, "parse_scenario", interrupted)
    with pytest.raises(Interrupted):
        sweep.execute_batch(spec.tasks())
