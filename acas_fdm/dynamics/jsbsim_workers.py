"""Worker processes for :class:`~acas_fdm.dynamics.jsbsim_model.JSBSimDynamics`.

``FGFDMExec`` cannot be pickled and ``run()`` holds the GIL, so parallel means processes that
own their aircraft. Each worker owns a contiguous slice of the fleet (a
:class:`~acas_fdm.dynamics.jsbsim_model.LocalFleet`, with its own generated model folder);
each cycle the main process sends every worker its setpoints first, then gathers the raw
states, so the workers run the cycle concurrently. The raw JSBSim values travel as float64
arrays and are converted in the main process: the result is bit-for-bit the one-process result.

Processes are started with ``spawn`` (no inherited threads or JSBSim state).
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import traceback
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from acas_fdm.dynamics.base import F64, DynamicsError, Envelope
from acas_fdm.dynamics.jsbsim_model import RAW_PROPS

START_METHOD = "spawn"
JOIN_TIMEOUT_S = 10.0


def _serve(conn: Connection, rate_hz: float) -> None:
    """Worker loop: ('reset', starts, envelopes) | ('step', b, v, t, n) | ('close',)."""
    from acas_fdm.dynamics.jsbsim_model import LocalFleet

    fleet = LocalFleet(rate_hz)
    try:
        while True:
            msg = conn.recv()
            op = msg[0]
            try:
                if op == "reset":
                    conn.send(("ok", fleet.reset(msg[1], msg[2])))
                elif op == "step":
                    conn.send(("ok", fleet.step(msg[1], msg[2], msg[3], msg[4])))
                elif op == "close":
                    conn.send(("ok", None))
                    return
                else:
                    conn.send(("error", f"unknown worker request {op!r}"))
            except DynamicsError as exc:
                conn.send(("error", str(exc)))
            except Exception:
                conn.send(("error", "worker failed:\n" + traceback.format_exc()))
    except (EOFError, KeyboardInterrupt):
        return
    finally:
        fleet.close()


def split(n: int, workers: int) -> list[slice]:
    """Contiguous, balanced slices of ``n`` aircraft over ``workers`` (empty ones dropped)."""
    bounds = np.linspace(0, n, min(workers, max(n, 1)) + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b > a]


class WorkerPool:
    """``workers`` processes, each flying a slice of the fleet."""

    def __init__(self, workers: int, rate_hz: float) -> None:
        ctx: Any = mp.get_context(START_METHOD)
        self._conns: list[Connection] = []
        self._procs: list[Any] = []
        for _ in range(workers):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, rate_hz), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        self._slices: list[slice] = []

    @property
    def pids(self) -> list[int]:
        return [int(p.pid) for p in self._procs]

    def _gather(self, used: int) -> F64:
        parts: list[F64] = []
        errors: list[str] = []
        for conn in self._conns[:used]:
            try:
                status, payload = conn.recv()
            except (EOFError, OSError):
                status, payload = "error", "a JSBSim worker process died"
            if status == "ok":
                parts.append(payload)
            else:
                errors.append(str(payload))
        if errors:
            raise DynamicsError(errors[0])
        return np.vstack(parts) if parts else np.zeros((0, len(RAW_PROPS)))

    def reset(self, starts: list[Any], envelopes: list[Envelope]) -> F64:
        self._slices = split(len(starts), len(self._conns))
        for conn, sl in zip(self._conns, self._slices, strict=False):
            conn.send(("reset", starts[sl], envelopes[sl]))
        for conn in self._conns[len(self._slices) :]:
            conn.send(("reset", [], []))
        raw = self._gather(len(self._conns))
        return raw

    def step(self, bank_rad: F64, vs_mps: F64, tas_mps: F64, n_steps: int) -> F64:
        if not self._slices:
            return np.zeros((0, len(RAW_PROPS)))
        for conn, sl in zip(self._conns, self._slices, strict=False):
            conn.send(("step", bank_rad[sl], vs_mps[sl], tas_mps[sl], n_steps))
        return self._gather(len(self._slices))

    def close(self) -> None:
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
