"""Worker processes for :class:`~acas_fdm.dynamics.jsbsim_model.JSBSimDynamics`.

``FGFDMExec`` cannot be pickled and ``run()`` holds the GIL, so parallel means processes that
own their aircraft. With ``workers=N`` the fleet is cut into N shares balanced by the types'
step cost (:func:`assign`); the main process flies the first share itself (a
:class:`~acas_fdm.dynamics.jsbsim_model.LocalFleet`) and each of N - 1 worker processes owns
another (a ``LocalFleet`` with its own generated model folder): N processes fly aircraft.
Each cycle the main process sends every worker its setpoints first, flies its own share,
then gathers the raw states, so all shares run the cycle concurrently; reset (load and trim)
runs the same way. The raw JSBSim values travel as float64 arrays and are converted in the
main process: the result is bit-for-bit the one-process result.

Measured on the 2-vCPU VM (16 airliners, cycle 10 s, ``benchmarks/bench_workers.py``):

- IPC: a round trip of one share's setpoints and states over a pipe is ~80 us against
  ~90 ms of stepping per cycle (0.1 %), so pickled arrays over a pipe are kept; shared
  memory would save nothing measurable. Flying a share in the main process saves one
  process's start-up and that share's IPC.
- Balance: by count the two halves of the convergence fleet differ by 4 % in step cost
  (:data:`STEP_COST`), and the first worker's stepping CPU was 1-6 % above the second's;
  balanced, the shares differ by 0.2 % in cost and the two processes' CPU by ~1.5 %.
- Two busy vCPUs slow each other: a JSBSim fleet's stepping CPU rises while the other vCPU
  runs anything, by about as much for a pure-Python spin loop (8 %, 11 % in two interleaved
  runs) as for a second JSBSim fleet (7 %, 8 %) or a 128 MB memory copy (3 %, 8 %); pinning
  the two fleets to a vCPU each did not help (-2 %, +3 %). So it is the VM's cores, not
  cache or memory traffic of ours (and BLAS threads play no part: stepping does no BLAS).
  On the idle machine (other load <= 0.02 cores, six runs of 3 repeats) two processes used
  1.01-1.31x the CPU of one (median 1.21; one process alone ran at 3.96-5.26 s, two at
  2.74-3.08 s of wall stepping), so the wall speed-up was 1.43-1.85 for stepping (median
  1.50) and 1.43-1.84 in total. Part of that was ours: with blocking waits at the cycle
  barrier, a halted vCPU comes back slower (~13 ms of wall per barrier), so both sides now
  spin for up to :data:`SPIN_S` before blocking; since then ``--workers 2`` flies 1.00-1.01
  of the speed of two independent processes with no communication at all (the
  benchmark's ceiling column; 1.75-1.95x over one process, as the host's speed drifts).
- A busy machine: a spinning wait holds a CPU that another runnable task wants (a job of
  someone else's, or the other side of the barrier sharing a CPU with one) and keeps the
  scheduler from moving that task onto it, so a wait spins only while no more tasks are
  runnable than there are CPUs (:func:`runnable_tasks`, :data:`ADAPTIVE_SPIN`) and blocks
  otherwise; on an idle machine nothing changes. A barrier cannot win back what a busy
  machine takes, though: a share that waits for the other one gives its CPU to the other
  jobs, where independent processes would each keep theirs (docs/scale.md).

Start-up: a spawned worker starts an interpreter and imports numpy, jsbsim and the package
(~0.3 s of CPU here) before it can load its aircraft, which put the 16-airliner reset at
0.44 s against 0.26 s in one process. A forked worker starts in milliseconds (reset 0.21-0.24 s),
so workers are forked where that is safe: on Linux, when this process runs no other Python
thread (a thread holding a lock at the fork could deadlock the child). The pool is created
before any aircraft of its own is loaded, the child never touches the parent's objects it
inherits (other ``FGFDMExec``s, model folders) and leaves through ``os._exit``, so nothing
of the parent is run or removed twice. Elsewhere workers are spawned (set
:data:`START_METHOD` to force one); the results are the same either way.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import numpy as np
from numpy.typing import NDArray

from acas_fdm.dynamics.base import F64, DynamicsError, Envelope
from acas_fdm.dynamics.jsbsim_model import RAW_PROPS, LocalFleet, quiet_logger

# None: ``fork`` on Linux while this process runs one Python thread, else ``spawn``.
START_METHOD: str | None = None
JOIN_TIMEOUT_S = 10.0
# With ``workers=N`` this process flies one share and N - 1 worker processes the others;
# False: N workers fly them all and this process only waits (the layout before).
IN_PROCESS = True
# A spawned worker needs no BLAS threads (it stacks rows); OpenBLAS starting one per core costs
# ~0.1 s of the worker's start-up here.
CHILD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
# Relative cost of a 120 Hz model step per type (generated model with the autopilot), thread
# CPU per step of 60 interleaved runs over the 737's, lowest and median (loaded machine):
# 787-8 1.14 / 1.15, A320 1.17 / 1.25, B747 1.01 / 1.03, MD11 0.97 / 1.01. By count alone
# the 16-airliner convergence puts 8.63 of 16.93 on one of two processes (1.96x at best).
# Waits at the cycle barrier are spun for up to this long before blocking (both sides: the
# main process gathering states, a worker waiting for its next setpoints). Measured on the
# 2-vCPU VM, 16 airliners, 10 s cycles (benchmarks/bench_workers.py, idle, median of 6):
# with blocking waits ``--workers 2`` reached 0.84 of two independent processes flying the
# same shares, and 0.97 with 60 s cycles (five barriers instead of thirty): each barrier at
# which a vCPU halted cost ~13 ms of wall and ~20 ms of CPU, the price of a halted vCPU
# coming back, not of the ~80 us pipe round trip.
SPIN_S = 0.05
# On a busy machine a spinning wait takes a CPU from a task that needs it: from the other side
# of the barrier when it shares a CPU with another job (the spinner's CPU looks busy, so the
# scheduler does not move that job onto it). So a wait spins only while no more tasks are
# runnable than there are CPUs (``/proc/loadavg``, read at once and then every this long,
# ~10 us a read) and blocks otherwise; :data:`ADAPTIVE_SPIN` False: always spin (as before).
CROWD_CHECK_S = 0.002
ADAPTIVE_SPIN = True
STEP_COST = {"737": 1.0, "787-8": 1.14, "A320": 1.2, "B747": 1.02, "MD11": 0.98}


def runnable_tasks() -> int | None:
    """Tasks runnable on the machine right now, this one included (Linux ``/proc/loadavg``'s
    fourth field, ``running/total``); None where it cannot be read."""
    try:
        with open("/proc/loadavg", "rb") as f:
            return int(f.read().split()[3].split(b"/")[0])
    except (OSError, IndexError, ValueError):
        return None


def cores() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _crowded(n_cores: int) -> bool:
    """More tasks want a CPU than there are CPUs: a spinning wait would take one from them
    (:data:`SPIN_S`). Unknown (no ``/proc``): not crowded."""
    n = runnable_tasks()
    return n is not None and n > n_cores


def _await(conn: Connection, spin_s: float, n_cores: int = 0) -> None:
    """Return when ``conn`` has something to read: poll it in a busy loop for up to ``spin_s``,
    then block. A vCPU that halts at every cycle barrier comes back slower on this VM (see
    :data:`SPIN_S`), so a short wait is spun, not slept, but only while the machine has a
    CPU to spare: with ``n_cores`` given, the wait blocks at once (and a spin stops, checked
    every :data:`CROWD_CHECK_S`) when more tasks are runnable than there are CPUs, so that
    the other side of the barrier (or whatever else runs) gets the CPU and the scheduler can
    move a task to it."""
    if conn.poll(0.0):
        return
    now = time.perf_counter()
    deadline = now + spin_s
    check = now  # the first check at once
    while not conn.poll(0.0):
        now = time.perf_counter()
        if now >= deadline:
            break
        if n_cores and now >= check:
            if _crowded(n_cores):
                break
            check = now + CROWD_CHECK_S
    else:
        return
    conn.poll(None)


def _serve(conn: Connection, rate_hz: float, spin_s: float = SPIN_S, n_cores: int = 0) -> None:
    """Worker loop: ('reset', starts, envelopes) | ('step', b, v, t, n, wind) | ('close',);
    waits as :func:`_await` with ``spin_s`` and ``n_cores``."""
    quiet_logger()  # imports jsbsim before the first request
    fleet = LocalFleet(rate_hz)
    try:
        while True:
            _await(conn, spin_s, n_cores)
            msg = conn.recv()
            op = msg[0]
            try:
                if op == "reset":
                    conn.send(("ok", fleet.reset(msg[1], msg[2])))
                elif op == "step":
                    conn.send(("ok", fleet.step(msg[1], msg[2], msg[3], msg[4], msg[5])))
                elif op == "close":
                    conn.send(("ok", None))
                    return
                else:
                    conn.send(("error", f"unknown worker request {op!r}"))
            except DynamicsError as exc:
                conn.send(("error", str(exc)))
            except Exception:
                conn.send(("error", "worker failed:\n" + traceback.format_exc()))
    except (EOFError, KeyboardInterrupt, OSError):
        # The parent is gone (stopped by a signal: its end of the pipe is closed): nothing
        # to answer, no traceback.
        return
    finally:
        fleet.close()


def start_method() -> str:
    """How workers start: :data:`START_METHOD` if set; else ``fork`` where it is safe here
    (Linux, no other Python thread that could hold a lock), else ``spawn``."""
    if START_METHOD is not None:
        return START_METHOD
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return "fork"
    return "spawn"


@contextlib.contextmanager
def _child_environment() -> Iterator[None]:
    """:data:`CHILD_ENV` (where not set) in the environment a spawned process starts with;
    this process's own libraries, already loaded, do not read it again."""
    added = {k: v for k, v in CHILD_ENV.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


@dataclass(frozen=True)
class Share:
    """The aircraft one process flies: fleet indices (ascending) and their summed cost."""

    index: NDArray[np.intp]
    cost: float


def step_cost(type_name: str) -> float:
    """Relative cost of one model step of a type (:data:`STEP_COST`; unknown types 1.0)."""
    return STEP_COST.get(type_name, 1.0)


def assign(types: list[str], parts: int) -> list[Share]:
    """``parts`` shares of the fleet balanced by step cost: longest first, each to the least
    loaded share, then moves and swaps out of the busiest share while they lower it.
    Deterministic (ties to the lower index); some shares may be empty."""
    cost = [step_cost(t) for t in types]
    load = [0.0] * parts
    members: list[list[int]] = [[] for _ in range(parts)]
    for i in sorted(range(len(types)), key=lambda k: (-cost[k], k)):
        p = min(range(parts), key=lambda q: (load[q], q))
        members[p].append(i)
        load[p] += cost[i]
    for _ in range(4 * len(types) + 1):
        hi = max(range(parts), key=lambda q: (load[q], -q))
        best: tuple[float, int, int, int] | None = None  # (pair max, share, out, in)
        for lo in range(parts):
            if lo == hi:
                continue
            for a in members[hi]:
                for b in [-1, *members[lo]]:
                    d = cost[a] - (cost[b] if b >= 0 else 0.0)
                    new = max(load[hi] - d, load[lo] + d)
                    if new < load[hi] - 1e-9 and (best is None or new < best[0] - 1e-12):
                        best = (new, lo, a, b)
        if best is None:
            break
        _, lo, a, b = best
        members[hi].remove(a)
        members[lo].append(a)
        load[hi] -= cost[a]
        load[lo] += cost[a]
        if b >= 0:
            members[lo].remove(b)
            members[hi].append(b)
            load[lo] -= cost[b]
            load[hi] += cost[b]
    return [Share(np.array(sorted(m), dtype=np.intp), sum(cost[i] for i in m)) for m in members]


class WorkerPool:
    """``workers`` processes flying the fleet: with ``in_process`` (the default) this process
    flies one share itself and ``workers - 1`` spawned processes fly the others, else
    ``workers`` spawned processes fly them all and this process only waits."""

    def __init__(self, workers: int, rate_hz: float, *, in_process: bool | None = None) -> None:
        if in_process is None:
            in_process = IN_PROCESS
        ctx: Any = mp.get_context(start_method())
        self._local: LocalFleet | None = None
        self._parts = workers
        self._conns: list[Connection] = []
        self._procs: list[Any] = []
        self._cores = cores() if ADAPTIVE_SPIN else 0
        for _ in range(workers - 1 if in_process else workers):
            parent, child = ctx.Pipe()
            args = (child, rate_hz, SPIN_S, self._cores)
            proc = ctx.Process(target=_serve, args=args, daemon=True)
            with _child_environment():
                proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        if in_process:  # after the fork: the children have no copy of it
            self._local = LocalFleet(rate_hz)
        self._shares: list[Share] = []
        self._n = 0

    @property
    def pids(self) -> list[int]:
        """The processes flying aircraft: this one first when it flies a share."""
        return ([os.getpid()] if self._local is not None else []) + self.spawned_pids

    @property
    def spawned_pids(self) -> list[int]:
        return [int(p.pid) for p in self._procs]

    def _run(self, local_call: Any, requests: list[tuple[Any, ...]]) -> F64:
        """Send the requests, run the local share, gather: the shares' rows in fleet order."""
        for conn, req in zip(self._conns, requests, strict=True):
            conn.send(req)
        results: list[tuple[str, Any]] = []
        if self._local is not None:
            try:
                results.append(("ok", local_call()))
            except DynamicsError as exc:
                results.append(("error", str(exc)))
        for conn in self._conns:
            try:
                _await(conn, SPIN_S, self._cores)
                results.append(conn.recv())
            except (EOFError, OSError):
                results.append(("error", "a JSBSim worker process died"))
        raw = np.empty((self._n, len(RAW_PROPS)), dtype=np.float64)
        errors: list[tuple[int, str]] = []
        for share, (status, payload) in zip(self._shares, results, strict=True):
            if status == "ok":
                raw[share.index] = payload
            else:
                errors.append((int(share.index[0]) if share.index.size else self._n, payload))
        if errors:
            raise DynamicsError(min(errors)[1])  # the first aircraft's, whoever flies it
        return raw

    def reset(self, starts: list[Any], envelopes: list[Envelope]) -> F64:
        self._n = len(starts)
        self._shares = assign([s.type_name for s in starts], self._parts)
        local, remote = self._split(self._shares)
        requests = [
            ("reset", [starts[i] for i in sh.index], [envelopes[i] for i in sh.index])
            for sh in remote
        ]

        def local_reset() -> F64:
            assert self._local is not None and local is not None
            return self._local.reset(
                [starts[i] for i in local.index], [envelopes[i] for i in local.index]
            )

        return self._run(local_reset, requests)

    def _split(self, shares: list[Share]) -> tuple[Share | None, list[Share]]:
        if self._local is None:
            return None, shares
        return shares[0], shares[1:]

    def step(
        self,
        bank_rad: F64,
        vs_mps: F64,
        tas_mps: F64,
        n_steps: int,
        wind_ned_fps: F64 | None = None,
    ) -> F64:
        local, remote = self._split(self._shares)
        w = wind_ned_fps
        requests = [
            (
                "step",
                bank_rad[sh.index],
                vs_mps[sh.index],
                tas_mps[sh.index],
                n_steps,
                None if w is None else w[sh.index],
            )
            for sh in remote
        ]

        def local_step() -> F64:
            assert self._local is not None and local is not None
            i = local.index
            wi = None if w is None else w[i]
            return self._local.step(bank_rad[i], vs_mps[i], tas_mps[i], n_steps, wi)

        return self._run(local_step, requests)

    def close(self) -> None:
        if self._local is not None:
            self._local.close()
            self._local = None
        for conn in self._conns:
            try:
                conn.send(("close",))
                conn.recv()
            except (OSError, EOFError, BrokenPipeError):
                pass
            conn.close()
        for proc in self._procs:
            proc.join(JOIN_TIMEOUT_S)
            if proc.is_alive():
                proc.terminate()
                proc.join(JOIN_TIMEOUT_S)
        self._conns = []
        self._procs = []
