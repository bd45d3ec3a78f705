"""Sweeps: a grid of scenarios (parameters x seeds x model x resolver x logic configuration)
run in parallel and resumably, on local worker processes or a Dask distributed cluster.

Outputs in the sweep's folder:
- ``runs.csv``: a row per run, appended (and flushed) as each run finishes, so a sweep that
  dies loses nothing; running the same sweep again skips the runs already there. At the end
  the file is rewritten in grid order. Point-mass runs fly in small batches (one vectorised
  state, :func:`acas_fdm.simulation.run_batch`, results bit-identical to single runs): their
  rows are appended when their batch ends, and a batched run's ``wall_s`` is its share of
  the batch's wall time.
- ``cells.csv``: per grid cell, aggregates over seeds (means and 95 % confidence intervals).
- ``fig11-<config>[-<model>-<resolver>].png``: the paper's Figure 11 per configuration.
- ``risk.csv`` and ``risk.png`` for an encounter set (the base scenario's generator is
  ``encounter`` or ``lincoln``, one encounter per seed, ``none`` among the resolvers): the
  risk ratios, induced risk and nuisance of each resolver against the unequipped runs
  (:mod:`acas_fdm.io.risk_file`); ``failures.csv``, the equipped runs that lost separation
  by kind (passive intruder, climbing, crossing angle, induced or not), each written as a
  plain scenario file in ``failures/`` to replay (``acas-fdm fly FILE``).

The sweep-file format is described in :mod:`acas_fdm.io.sweep_file`.
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import math
import os
import sys
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from acas_fdm.errors import InputError
from acas_fdm.io.sweep_file import (
    LEADING_COLUMNS,
    TRAILING_COLUMNS,
    RunTask,
    SweepSpec,
    format_value,
    load_sweep,
    parse_sweep,
)
from acas_fdm.scenario import Model

if TYPE_CHECKING:
    import pandas as pd

    from acas_fdm.scenario import Scenario
    from acas_fdm.simulation import RunResult

METRIC_COLUMNS = (
    "conflicts",
    "conflict_pairs",
    "los",
    "los_events",
    "nmac",
    "los_equipped",
    "nmac_equipped",
    "min_sep_nm",
    "mean_deviation_pct",
    "max_deviation_pct",
    "not_reached",
    "max_alt_dev_ft",
    "max_alt_excess_ft",
    "max_xtrack_nm",
    "max_bank_reversals",
    "max_vs_reversals",
    "incompatible_pairs",
    "incompatible_cycles",
    "min_h_2v0_nm",
    "weight",
    "simulated_s",
    "wall_s",
)
MAX_BATCH = 512  # point-mass runs per batch at most
# ... and aircraft per batch at most, when the batch size is automatic: 512 runs of a
# two-aircraft encounter, 64 of a 16-aircraft polygon (the per-cycle Python overhead is
# shared by the whole batch; measured: 83 ms per encounter run in batches of 32, 18 ms in
# batches of 512).
MAX_BATCH_AIRCRAFT = 1024
STATUS_OK = "ok"
STATUS_FAILED = "failed"
RUNS_FILE = "runs.csv"
CELLS_FILE = "cells.csv"
RISK_FILE = "risk.csv"
ENCOUNTER_KINDS = ("encounter", "lincoln")

Row = dict[str, str]
_IN_POOL_WORKER = False  # set in local worker processes by _worker_init


def _worker_init() -> None:
    """Local worker processes die with the sweep (Linux: parent-death signal) and on SIGTERM."""
    import signal

    global _IN_POOL_WORKER
    _IN_POOL_WORKER = True
    # Not the sweep's own handler (forked with it): SIGTERM stops an idle worker quietly.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL("libc.so.6", use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def run_columns(spec: SweepSpec) -> list[str]:
    """The columns of runs.csv for this sweep."""
    return [*LEADING_COLUMNS, *spec.columns, *TRAILING_COLUMNS, *METRIC_COLUMNS]


def _num(v: float) -> str:
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return repr(round(float(v), 6))


def _task_row(task: RunTask) -> Row:
    """A run's row with the task's columns filled, the metrics empty, status ok."""
    row: Row = {
        "run_key": task.key,
        "config": task.config,
        "model": task.model,
        "resolver": task.resolver,
        **{col: format_value(v) for col, v in task.params},
        "seed": str(task.seed),
        "status": STATUS_OK,
        "reason": "",
    }
    for col in METRIC_COLUMNS:
        row[col] = ""
    return row


def _failed(row: Row, exc: BaseException) -> Row:
    message = " ".join(str(exc).split()) or "(no message)"
    row["status"] = STATUS_FAILED
    row["reason"] = f"{type(exc).__name__}: {message}"
    return row


def _metrics(row: Row, result: RunResult) -> Row:
    if result.status != "complete":
        return _failed(row, RuntimeError(f"run {result.status}"))
    row.update(
        conflicts=_num(result.conflicts),
        conflict_pairs=_num(result.conflict_pairs),
        los=_num(result.los),
        los_events=_num(result.los_events),
        nmac=_num(result.nmac),
        los_equipped=_num(result.los_equipped),
        nmac_equipped=_num(result.nmac_equipped),
        min_sep_nm=_num(result.min_sep_nm),
        mean_deviation_pct=_num(result.mean_deviation_pct),
        max_deviation_pct=_num(result.max_deviation_pct),
        not_reached=_num(result.not_reached),
        max_alt_dev_ft=_num(result.max_alt_dev_ft),
        max_alt_excess_ft=_num(result.max_alt_excess_ft),
        max_xtrack_nm=_num(result.max_xtrack_nm),
        max_bank_reversals=_num(result.max_bank_reversals),
        max_vs_reversals=_num(result.max_vs_reversals),
        incompatible_pairs=_num(result.incompatible_pairs),
        incompatible_cycles=_num(result.incompatible_cycles),
        min_h_2v0_nm=_num(result.min_h_2v0_nm),
        weight=repr(float(result.weight)),
        simulated_s=_num(result.simulated_s),
    )
    return row


@contextmanager
def _worker_interrupts() -> Iterator[None]:
    """An interruption of the worker itself is not a failed run: a signalled pool worker
    stops (the run is redone on resume), elsewhere it propagates."""
    from acas_fdm.simulation import Interrupted

    try:
        yield
    except Interrupted:
        if _IN_POOL_WORKER:
            os._exit(143)
        raise


def execute_task(task: RunTask) -> Row:
    """Fly one run and return its runs.csv row. Any exception is recorded, not raised
    (except an interruption of the worker itself, so that a resumed sweep redoes the run)."""
    return execute_batch([task])[0]


def execute_batch(tasks: Sequence[RunTask]) -> list[Row]:
    """Fly runs together (:func:`acas_fdm.simulation.run_batch`, one vectorised state for
    the runs of the same :func:`~acas_fdm.simulation.batch_key`) and return their rows,
    in order. A run is the same whether flown alone or in a batch. A failing run is
    recorded with its reason: when a batch fails, its runs are flown again one by one, so
    that only the failing ones are recorded as failed. ``wall_s`` of a batched run is its
    share of the batch's wall time."""
    from dataclasses import replace

    from acas_fdm import simulation
    from acas_fdm.io.scenario_file import parse_scenario
    from acas_fdm.logic.params import Resolver

    t0_s = time.perf_counter()
    rows = [_task_row(task) for task in tasks]
    groups: dict[tuple[object, ...], list[tuple[int, Scenario]]] = {}
    # The runs of one encounter with other resolvers share its parse (a generator's draw).
    parsed: dict[str, Scenario] = {}
    with _worker_interrupts():
        for k, task in enumerate(tasks):
            try:
                doc = {key: v for key, v in task.document.items() if key != "resolver"}
                doc_key = repr(sorted(doc.items()))
                base = parsed.get(doc_key)
                if base is None:
                    base = parse_scenario(doc, Path(task.source), task.name)
                    parsed[doc_key] = base
                resolver = Resolver(task.document.get("resolver", Resolver.SFF.value))
                scenario = replace(base, logic=replace(base.logic, resolver=resolver))
            except simulation.Interrupted:
                raise  # a SIGTERM while parsing stops the sweep, as during a flight
            except Exception as exc:  # a failing run is data: recorded, the sweep goes on
                _failed(rows[k], exc)
            else:
                groups.setdefault(simulation.batch_key(scenario), []).append((k, scenario))
        for group in groups.values():
            try:
                results = simulation.run_batch([sc for _, sc in group])
            except simulation.Interrupted:
                raise
            except Exception as exc:
                if len(group) == 1:
                    _failed(rows[group[0][0]], exc)
                    continue
                for k, _ in group:  # alone, each run records its own failure
                    rows[k] = execute_task(tasks[k])
                continue
            for (k, _), result in zip(group, results, strict=True):
                _metrics(rows[k], result)
    wall_s = (time.perf_counter() - t0_s) / max(len(tasks), 1)
    for row in rows:
        if row["wall_s"] == "":
            row["wall_s"] = _num(wall_s)
    return rows


def batches(
    tasks: Sequence[RunTask], size: int, max_aircraft: int | None = None
) -> list[list[RunTask]]:
    """The tasks in batches that can fly together: point-mass runs that differ only in
    their seed, detection range and resolver, with at most ``size`` runs (and
    ``max_aircraft`` aircraft, if given) of each resolver, in grid order within a
    resolver; every other run alone. A batch flies one vectorised state per resolver, and
    the runs of an encounter with every resolver share one draw of its generator. Largest
    batches (by aircraft) first, so that the workers finish together."""
    groups: dict[str, list[RunTask]] = {}
    out: list[list[RunTask]] = []
    for task in tasks:
        if task.model != Model.POINTMASS.value or size <= 1:
            out.append([task])
            continue
        doc = copy.deepcopy(task.document)
        doc.pop("seed", None)
        doc.pop("resolver", None)  # one batch flies every resolver of its encounters
        logic = doc.get("logic")
        if isinstance(logic, dict):
            logic.pop("range_nm", None)
        groups.setdefault(repr(sorted(doc.items())), []).append(task)
    for group in groups.values():
        k = size if max_aircraft is None else min(size, max(1, max_aircraft // _aircraft(group[0])))
        # Grid order puts resolvers outermost: interleave them, so that a batch holds the
        # same seeds with every resolver (k runs of each: one vectorised state each).
        by_resolver: dict[str, list[RunTask]] = {}
        for task in group:
            by_resolver.setdefault(task.resolver, []).append(task)
        lanes = list(by_resolver.values())
        longest = max(len(lane) for lane in lanes)
        for i in range(0, longest, k):
            out.append([t for lane in lanes for t in lane[i : i + k]])
    return sorted(out, key=lambda b: -len(b) * _aircraft(b[0]))


def _aircraft(task: RunTask) -> int:
    """The number of aircraft of a run, from its document (a cost estimate)."""
    gen = task.document.get("generator")
    if isinstance(gen, dict) and isinstance(gen.get("n"), int):
        return int(gen["n"])
    if isinstance(gen, dict) and gen.get("kind") in ENCOUNTER_KINDS:
        intruders = gen.get("intruders", 1)
        return 1 + (intruders if isinstance(intruders, int) else 1)
    aircraft = task.document.get("aircraft")
    return len(aircraft) if isinstance(aircraft, list) else 1


def batch_size(runs: int, workers: int) -> int:
    """Runs per batch: at least 4 batches per worker (balance, and little lost if the
    sweep dies: rows are written when their batch ends), at most ``MAX_BATCH``."""
    return max(1, min(MAX_BATCH, math.ceil(runs / (4 * max(workers, 1)))))


# --- runs.csv ---------------------------------------------------------------------------


def read_finished(path: Path, columns: list[str], *, retry_failed: bool = False) -> dict[str, Row]:
    """The complete rows of an existing runs.csv, by run key (a torn last line is dropped).

    The file is rewritten with exactly those rows, so appending to it is safe.
    """
    if not path.exists():
        return {}
    text = path.read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]  # the last row was cut while being written
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    rows: dict[str, Row] = {}
    if header is not None:
        if header != columns:
            raise InputError(
                path,
                None,
                "written by a different sweep (its columns differ); "
                "delete it or choose another --out",
            )
        for values in reader:
            if len(values) != len(columns):
                continue
            row = dict(zip(columns, values, strict=True))
            if row["status"] not in (STATUS_OK, STATUS_FAILED):
                continue
            if retry_failed and row["status"] == STATUS_FAILED:
                continue
            rows[row["run_key"]] = row
    write_rows(path, columns, rows.values())
    return rows


def write_rows(path: Path, columns: list[str], rows: Iterable[Row]) -> None:
    """Write runs.csv atomically (temporary file, then rename)."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for row in rows:
            w.writerow([row.get(c, "") for c in columns])
    os.replace(tmp, path)


class _Appender:
    """Appends rows to runs.csv, flushed at once."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.columns = columns
        new = not path.exists() or path.stat().st_size == 0
        self.file: IO[str] = path.open("a", newline="", encoding="utf-8")
        self.writer = csv.writer(self.file, lineterminator="\n")
        if new:
            self.writer.writerow(columns)
            self.file.flush()

    def append(self, row: Row) -> None:
        self.writer.writerow([row.get(c, "") for c in self.columns])
        self.file.flush()

    def close(self) -> None:
        self.file.close()


# --- executors ------------------------------------------------------------------------------


def _run_local(batches: list[list[RunTask]], workers: int) -> Generator[Row, None, None]:
    """Rows in completion order, from worker processes (inline for a single worker)."""
    if workers <= 1 or len(batches) <= 1:
        for batch in batches:
            yield from execute_batch(batch)
        return
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

    ctx = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init)
    try:
        # Keep a bounded window in flight so an interrupted sweep cancels quickly.
        pending: set[Future[list[Row]]] = set()
        it = iter(batches)
        window = 2 * workers
        for batch in it:
            pending.add(pool.submit(execute_batch, batch))
            if len(pending) >= window:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield from fut.result()
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(execute_batch, nxt))
    except BaseException:
        # Interrupted (Ctrl-C, SIGTERM) or closed early: the runs in flight are redone on
        # resume, so their workers stop now rather than finish them.
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(batches: list[list[RunTask]], scheduler: str) -> Generator[Row, None, None]:
    """Rows in completion order, from a Dask distributed cluster at ``scheduler``."""
    import uuid

    from dask.distributed import Client, as_completed

    from acas_fdm.simulation import Interrupted

    token = uuid.uuid4().hex[:8]  # two sweeps sharing a cluster never share task keys
    with Client(scheduler) as client:
        futures = {
            client.submit(
                execute_batch, batch, key=f"acas-sweep-{token}-{batch[0].key}", pure=False
            ): batch
            for batch in batches
        }
        for fut in as_completed(futures):
            try:
                rows = fut.result()
            except Interrupted:
                raise  # a SIGTERM of the sweep itself while it waits
            except Exception as exc:  # the worker died (e.g. KilledWorker): recorded
                rows = [_failed(_task_row(task), exc) for task in futures[fut]]
            yield from rows


# --- aggregates -----------------------------------------------------------------------------


def _ci95(values: pd.Series) -> float:
    n = int(values.count())
    if n < 2:
        return float("nan")
    from scipy import stats

    return float(stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n))


def cells(runs: pd.DataFrame, spec: SweepSpec) -> pd.DataFrame:
    """Aggregates per grid cell over seeds (ok runs only; failed runs are counted)."""
    import pandas as pd

    keys = ["config", "model", "resolver", *spec.columns]
    out = []
    for cell, group in runs.groupby(keys, sort=False):
        ok = group[group["status"] == STATUS_OK]
        rec: dict[str, Any] = dict(
            zip(keys, cell if isinstance(cell, tuple) else (cell,), strict=True)
        )
        rec["runs"] = len(group)
        rec["failed"] = int((group["status"] != STATUS_OK).sum())
        for col in ("conflicts", "los", "mean_deviation_pct"):
            vals = pd.to_numeric(ok[col], errors="coerce")
            rec[f"{col}_mean"] = float(vals.mean()) if len(vals) else float("nan")
            rec[f"{col}_ci95"] = _ci95(vals)
        for col, how in (
            ("los", "max"),
            ("nmac", "max"),
            ("max_deviation_pct", "max"),
            ("not_reached", "sum"),
            ("min_sep_nm", "min"),
            ("max_alt_dev_ft", "max"),
        ):
            vals = pd.to_numeric(ok[col], errors="coerce")
            rec[f"{col}_{how}"] = float(getattr(vals, how)()) if len(vals) else float("nan")
        out.append(rec)
    return pd.DataFrame(out)


def _plots(cell_df: pd.DataFrame, spec: SweepSpec, out_dir: Path) -> list[Path]:
    from acas_fdm.io.plots_sweep import figure11

    cols = spec.columns
    if not cols or cell_df.empty:
        return []
    paths = {p.path: p.column for p in spec.params}
    x = paths.get("logic.range_nm", cols[0])
    curve = paths.get("generator.n")
    if curve is None or curve == x:
        curve = next((c for c in cols if c != x), None)
    others = [c for c in cols if c not in (x, curve)]
    group_keys = ["config", "model", "resolver", *others]
    multi_mr = len(spec.models) > 1 or len(spec.resolvers) > 1
    written = []
    for key, group in cell_df.groupby(group_keys, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        config, model, resolver, *rest = key
        name = f"fig11-{config}"
        if multi_mr:
            name += f"-{model}-{resolver}"
        for col, v in zip(others, rest, strict=True):
            name += f"-{col}={v}"
        title = f"{spec.name}: {config} ({model}, {resolver})" + "".join(
            f", {c} = {v}" for c, v in zip(others, rest, strict=True)
        )
        path = out_dir / f"{name}.png"
        figure11(group, x=x, curve=curve, path=path, title=title)
        written.append(path)
    return written


# --- the sweep ------------------------------------------------------------------------------


def run_sweep(
    path_or_spec: str | Path | SweepSpec | Mapping[str, Any],
    *,
    out_dir: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    plot: bool | None = None,
    retry_failed: bool = False,
    on_row: Callable[[Row], None] | None = None,
    batch: int | None = None,
) -> pd.DataFrame:
    """Run (or resume) a sweep; return its runs as a DataFrame (grid order).

    ``path_or_spec``: a sweep file, a validated :class:`SweepSpec` or a parsed sweep document
    (its ``base`` relative to the current directory). ``workers`` defaults to the CPU count;
    with ``scheduler`` (a Dask scheduler address) the runs go to that cluster instead.
    ``batch``: point-mass runs flown together per task (default :func:`batch_size`; 1:
    every run alone). Rows are appended as each batch ends.
    """
    import pandas as pd

    if isinstance(path_or_spec, SweepSpec):
        spec = path_or_spec
    elif isinstance(path_or_spec, Mapping):
        spec = parse_sweep(path_or_spec, Path("<sweep>"), Path.cwd())
    else:
        spec = load_sweep(path_or_spec)
    out = Path(out_dir) if out_dir is not None else spec.out_dir
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(out, None, f"cannot create the output folder: {exc}") from None
    columns = run_columns(spec)
    runs_path = out / RUNS_FILE
    tasks = spec.tasks()
    finished = read_finished(runs_path, columns, retry_failed=retry_failed)
    todo = [t for t in tasks if t.key not in finished]
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if n_workers < 1:
        raise InputError(None, "--workers", f"expected an integer >= 1, got {n_workers}")
    if batch is not None and batch < 1:
        raise InputError(None, "--batch", f"expected an integer >= 1, got {batch}")

    from acas_fdm.io.progress import RunsProgress

    bar = RunsProgress(
        f"{spec.name} ({len(tasks) - len(todo)} runs done before)"
        if len(todo) < len(tasks)
        else spec.name,
        len(todo),
        sys.stderr if progress else None,
    )
    size = batch if batch is not None else batch_size(len(todo), n_workers)
    work = batches(todo, size, None if batch is not None else MAX_BATCH_AIRCRAFT)
    appender = _Appender(runs_path, columns)
    rows = _run_dask(work, scheduler) if scheduler else _run_local(work, n_workers)
    try:
        for row in rows:
            appender.append(row)
            finished[row["run_key"]] = row
            bar.update(failed=row["status"] != STATUS_OK)
            if on_row is not None:
                on_row(row)
    finally:
        rows.close()  # at once, also when interrupted: the local workers stop
        appender.close()
        bar.close()

    # Final rewrite in grid order (rows of an older grid with the same columns kept last).
    order = {t.key: t.index for t in tasks}
    ordered = sorted(finished.values(), key=lambda r: order.get(r["run_key"], len(order)))
    write_rows(runs_path, columns, ordered)
    runs = pd.DataFrame([r for r in ordered if r["run_key"] in order], columns=columns)
    runs.attrs["new_runs"] = bar.done
    for col in ("seed", *METRIC_COLUMNS):
        runs[col] = pd.to_numeric(runs[col], errors="coerce")
    for p in spec.params:  # numeric parameters as numbers (sorting, plots)
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in p.values):
            runs[p.column] = pd.to_numeric(runs[p.column])
    cell_df = cells(runs, spec)
    cell_df.to_csv(out / CELLS_FILE, index=False, float_format="%.6g")
    risk_df = risk(runs, spec, tasks)
    if risk_df is not None:
        from acas_fdm.io.risk_file import FAILURES_FILE, failure_table

        risk_df.to_csv(out / RISK_FILE, index=False, float_format="%.6g")
        failure_table(runs, tasks, out, spec.columns).to_csv(
            out / FAILURES_FILE, index=False, float_format="%.6g"
        )
    if plot if plot is not None else spec.plot:
        _plots(cell_df, spec, out)
        if risk_df is not None and not risk_df.empty:
            from acas_fdm.io.plots_sweep import risk_plot

            risk_plot(risk_df, runs, path=out / "risk.png", title=f"{spec.name}: safety")
    return runs


def is_encounter_sweep(spec: SweepSpec) -> bool:
    """An encounter set (one encounter per seed) judged against its unequipped runs: the
    base scenario draws its aircraft from an encounter generator and the resolvers include
    ``none`` and at least one other."""
    gen = spec.base.get("generator")
    kind = gen.get("kind") if isinstance(gen, dict) else None
    return kind in ENCOUNTER_KINDS and "none" in spec.resolvers and len(spec.resolvers) > 1


def risk(runs: pd.DataFrame, spec: SweepSpec, tasks: Sequence[RunTask]) -> pd.DataFrame | None:
    """risk.csv of an encounter sweep (:mod:`acas_fdm.io.risk_file`), None for any other."""
    if not is_encounter_sweep(spec):
        return None
    from acas_fdm.io.risk_file import risk_table
    from acas_fdm.io.scenario_file import parse_scenario
    from acas_fdm.units import NM

    h0_nm: dict[str, float] = {}
    for task in tasks:
        if task.config not in h0_nm:
            sc = parse_scenario(task.document, Path(task.source), task.name)
            h0_nm[task.config] = sc.logic.h0_m / NM
    return risk_table(runs, spec.columns, h0_nm)


# --- command line -----------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``acas-fdm sweep``."""
    parser.add_argument("file", metavar="FILE", type=Path, help="sweep file (TOML with [sweep])")
    parser.add_argument("--out", type=Path, default=None, help="output folder (overrides out)")
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"local worker processes (default: the CPU count, {os.cpu_count()})",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on the Dask distributed cluster at ADDRESS (e.g. tcp://host:8786)",
    )
    parser.add_argument(
        "--plot",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write the Figure 11 plots (default: the file's plot key, true)",
    )
    parser.add_argument(
        "--retry-failed", action="store_true", help="run again the runs recorded as failed"
    )
    parser.add_argument(
        "--batch",
        type=int,
        default=None,
        metavar="RUNS",
        help="point-mass runs flown together as one vectorised state (default: automatic, "
        f"at most {MAX_BATCH} runs and {MAX_BATCH_AIRCRAFT} aircraft; 1: every run alone)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """``acas-fdm sweep``: 0 when every run of the grid is recorded (failed runs included),
    128 + the signal when interrupted (130 Ctrl-C, 143 SIGTERM; run the same command again
    to resume)."""
    if args.workers is not None and args.workers < 1:
        raise InputError(None, "--workers", f"expected an integer >= 1, got {args.workers}")
    spec = load_sweep(args.file)
    out = args.out if args.out is not None else spec.out_dir
    from acas_fdm.simulation import Interrupted, stop_on_signals

    t0_s = time.perf_counter()
    try:
        with stop_on_signals():
            runs = run_sweep(
                spec,
                out_dir=out,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=not args.quiet,
                plot=args.plot,
                retry_failed=args.retry_failed,
                batch=args.batch,
            )
    except (KeyboardInterrupt, Interrupted) as exc:
        print(
            f"interrupted; finished runs are in {out / RUNS_FILE}; run again to resume",
            file=sys.stderr,
        )
        # As a shell reports a command killed by a signal: 128 + its number (130, 143).
        return 128 + (exc.signum if isinstance(exc, Interrupted) else 2)
    failed = int((runs["status"] != STATUS_OK).sum())
    print(
        f"{spec.name}: {len(runs)} runs ({runs.attrs.get('new_runs', 0)} new, {failed} failed) "
        f"in {time.perf_counter() - t0_s:.1f} s; "
        f"{out / RUNS_FILE}, {out / CELLS_FILE}"
    )
    if failed:
        reasons = runs.loc[runs["status"] != STATUS_OK, "reason"].value_counts()
        for reason, count in reasons.head(5).items():
            print(f"  {count} x {reason}")
    return 0
