"""The MIT Lincoln Laboratory correlated encounter model (``cor_v1``) as a generator of
two-aircraft encounters: ``[generator] kind = "lincoln"``.

The model file (``acas_fdm/data/lincoln/cor_v1.txt``, BSD-2-Clause, see the README
there) is the text format read by ``code/matlab/em_read.m`` of
Airspace-Encounter-Models/em-model-manned-bayes. What this module relies on:

File format: sections headed by a line ``# name``, each followed by its data line(s):
``labels_initial`` (comma-separated, quoted), ``G_initial`` (n rows of n 0/1: ``G[i, j]``
= 1 when variable i is a parent of j), ``r_initial`` (bins per variable), ``N_initial`` (one
line: for each variable in file order its count matrix of shape ``(r_i, q_i)``, column-major,
``q_i`` the product of its parents' ``r``), then the same four for the transition network
(``labels_transition``, ``G_transition``, ``r_transition``, ``N_transition``: counts only for
the variables after the initial ones, i.e. the ``(t+1)`` ones), ``boundaries`` (one line per
initial variable: bin edges, or ``*`` for a categorical variable), ``resample_rates`` (one
per initial variable). A parent configuration's column index is column-major over the
parents in increasing variable order, the first parent fastest (``asub2ind``).

cor_v1 variables (units of the file): A airspace class (1..4: B, C, D, other), L altitude
layer (1..5), chi (1: the intruder passes in front of own, 2: behind), beta (deg, 30-deg
bins: intruder heading relative to own heading at TCA), C1, C2 (categorical), v1, v2
(true airspeed, kt), dv1, dv2 (kt/s), dh1, dh2 (ft/min), dpsi1, dpsi2 (deg/s), hmd (NM),
vmd (ft). The transition network has ``dh_i(t+1)`` and ``dpsi_i(t+1)``; its temporal map
pairs each ``X(t)`` label with the ``X(t+1)`` one. The acceleration is constant over the
encounter (it has no transition variable).

Sampling (as ``bn_sample``/``dbn_sample``/``dbn_hierarchical_sample``): the initial network
in topological order, each variable drawn from the counts column of its parents'
configuration, with the Dirichlet prior of ``EncounterModel``, whose default is 0 (so: the
counts alone; a configuration with no counts gives the first bin, as ``select_random`` does
with all-zero weights); then, once per second, the transition variables in topological order,
parents taken from the *current* values (the ``(t+1)`` ones already drawn this step
included), and the ``(t+1)`` bins copied back to ``(t)``. A transition column with no counts
(a parent configuration never observed) keeps the current bin (the MATLAB code would take
the first bin). Dediscretization (``dediscretize``): uniform within the bin, except that
the bin whose edges straddle 0 (``dv``: (-0.25, 0.25) kt/s, ``dh``: (-400, 400) ft/min,
``dpsi``: (-0.25, 0.25) deg/s) gives exactly 0. Within-bin resampling (``resample_events``):
each second a variable of nonzero resample rate (dh, dpsi) redraws its value within its
current bin with that probability; a bin change always draws a new value.

Encounter geometry (the Julia reimplementation ``CorrAEMImpl`` of SISLES.jl, Stanford, by
the model's co-authors' group; the Lincoln repository has no correlated-model geometry
code): 50 s windows, the time of closest approach (TCA) at t = 40 s. At TCA own flies
heading 0 (in a frame of its own), the intruder heading beta; the intruder sits at hmd from
own, perpendicular to the relative velocity ``v2 (cos beta, sin beta) - v1 (1, 0)``, on the
side ahead of own (along own's heading) when chi = 1, behind when chi = 2. The intruder is
vmd below own in that code; vmd is unsigned in the model, so here the sign is drawn (50/50).
Own's altitude at TCA is uniform within the layer: 1: 1000-3000 ft, 2: 3000-10000 ft, 3:
10000-18000 ft, 4: 18000-29000 ft, 5: 29000-50000 ft (en route, above FL180: layers 4 and 5).

This generator: L is conditioned on ``layers`` (default the en-route 4 and 5, drawn in
proportion to their counts), own's TCA altitude is drawn uniformly in the layer below the
highest ceiling of ``types`` (the uniform law truncated, which is what rejection would give),
and a draw is kept only if it is flyable by at least one type for both aircraft: zero
acceleration bin (our aircraft fly one planned speed), every true airspeed of the track
inside :func:`tas_range_mps` at the altitudes flown, turn rates within ``g tan(bank) / V``,
vertical rates within ``[vs_min, vs_max]``, every altitude under the ceiling (and above
1000 ft). Tracks are integrated per second (Euler, as ``sample2track``): heading from the
turn rate, altitude from the vertical rate, position from speed and heading.
"""

from __future__ import annotations

import bisect
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from acas_fdm.aircraft import load_type
from acas_fdm.dynamics.base import Envelope
from acas_fdm.encounters.envelope import tas_range_mps
from acas_fdm.encounters.parametric import vs_ok
from acas_fdm.generators import ADDRESS_BASE
from acas_fdm.scenario import AircraftSpec, Equipage, Waypoint
from acas_fdm.units import DEG, FPM, FT, G0, KT, NM

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

MODEL_PATH = Path(__file__).resolve().parent.parent / "data" / "lincoln" / "cor_v1.txt"

WINDOW_S = 50  # samples per encounter: rates at t = 0..49, positions at t = 0..50
TCA_IN_WINDOW_S = 40  # time of closest approach within the window
LAYER_BANDS_FT: tuple[tuple[float, float], ...] = (
    (1000.0, 3000.0),
    (3000.0, 10000.0),
    (10000.0, 18000.0),
    (18000.0, 29000.0),
    (29000.0, 50000.0),
)
EN_ROUTE_LAYERS = (4, 5)  # 1-based, as the model file: above FL180
MIN_ALT_M = 1000.0 * FT  # the model's altitude scope
CAPTURE_M = 2.0 * NM  # waypoint capture radius of acas_fdm.routes.Routes
MIN_PLANNED_VS_MPS = 500.0 * FPM
WAYPOINT_STEP_S = 10  # the window's track is cut into straight legs of this length
DEFAULT_LEAD_S = 180.0
DEFAULT_AFTER_S = 300.0
# Draws whose aircraft start closer than this horizontally while within the vertical limit
# are rejected: an encounter must not start in conflict (the parametric generator's rule).
START_SEPARATION_M = 8.0 * NM
START_VERTICAL_M = 2000.0 * FT


@dataclass(frozen=True, eq=False)
class LincolnModel:
    """A parsed encounter-model file. Variables are 0-based here (the file is 1-based);
    bins are 0-based too. ``n_initial[i]`` has shape ``(r_i, q_i)``; ``n_transition[k]``
    is that of transition variable ``n_init + k``."""

    labels_initial: tuple[str, ...]
    parents_initial: tuple[tuple[int, ...], ...]
    r_initial: tuple[int, ...]
    n_initial: tuple[F64, ...]
    order_initial: tuple[int, ...]
    labels_transition: tuple[str, ...]
    parents_transition: tuple[tuple[int, ...], ...]
    r_transition: tuple[int, ...]
    n_transition: tuple[F64, ...]
    order_transition: tuple[int, ...]  # the dynamic (t+1) variables only, topological
    boundaries: tuple[F64 | None, ...]  # bin edges per initial variable, None: categorical
    zero_bins: tuple[int | None, ...]
    resample_rates: F64
    temporal_map: tuple[tuple[int, int], ...]  # (index of X(t), index of X(t+1))

    def index(self, label: str) -> int:
        """0-based index of an initial variable by its label (``"L"``, ``"\\dot h_1"``)."""
        return self.labels_initial.index(label)

    @property
    def n_init(self) -> int:
        return len(self.labels_initial)


def _topological(parents: Sequence[Sequence[int]], nodes: Sequence[int]) -> tuple[int, ...]:
    """Stable topological order of ``nodes`` (parents outside ``nodes`` count as given)."""
    todo = list(nodes)
    done: set[int] = set(range(len(parents))) - set(nodes)
    order: list[int] = []
    while todo:
        for v in todo:
            if all(p in done for p in parents[v]):
                order.append(v)
                done.add(v)
                todo.remove(v)
                break
        else:
            raise ValueError("the network is not acyclic")
    return tuple(order)


def _counts(
    values: F64, r: Sequence[int], parents: Sequence[Sequence[int]], nodes: range
) -> tuple[F64, ...]:
    out: list[F64] = []
    pos = 0
    for v in nodes:
        q = int(np.prod([r[p] for p in parents[v]])) if parents[v] else 1
        size = r[v] * q
        if pos + size > len(values):
            raise ValueError("count section shorter than the network needs")
        out.append(values[pos : pos + size].reshape((r[v], q), order="F").astype(float))
        pos += size
    if pos != len(values):
        raise ValueError(f"count section has {len(values) - pos} values more than needed")
    return tuple(out)


def parse_model(text: str) -> LincolnModel:
    """Parse the text of an encounter-model parameter file (em_read format)."""
    sections: dict[str, list[str]] = {}
    name: str | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            name = line[1:].strip()
            sections[name] = []
        elif name is not None and line:
            sections[name].append(line)
    need: tuple[str, ...] = (
        "labels_initial",
        "G_initial",
        "r_initial",
        "N_initial",
        "labels_transition",
    )
    need += ("G_transition", "r_transition", "N_transition", "boundaries", "resample_rates")
    missing = [s for s in need if s not in sections]
    if missing:
        raise ValueError(f"model file lacks section(s): {', '.join(missing)}")

    def labels(key: str) -> tuple[str, ...]:
        return tuple(s.strip().strip('"') for s in sections[key][0].split(","))

    def numbers(line: str) -> F64:
        return np.array([float(x) for x in line.split()], dtype=float)

    def graph(key: str, n: int) -> tuple[tuple[int, ...], ...]:
        rows = np.array([numbers(s) for s in sections[key][:n]])
        if rows.shape != (n, n):
            raise ValueError(f"{key}: expected a {n}x{n} matrix")
        return tuple(tuple(int(i) for i in np.flatnonzero(rows[:, j])) for j in range(n))

    lab_i = labels("labels_initial")
    n_i = len(lab_i)
    par_i = graph("G_initial", n_i)
    r_i = tuple(int(x) for x in numbers(sections["r_initial"][0]))
    cnt_i = _counts(numbers(sections["N_initial"][0]), r_i, par_i, range(n_i))
    lab_t = labels("labels_transition")
    n_t = len(lab_t)
    par_t = graph("G_transition", n_t)
    r_t = tuple(int(x) for x in numbers(sections["r_transition"][0]))
    cnt_t = _counts(numbers(sections["N_transition"][0]), r_t, par_t, range(n_i, n_t))
    bounds: list[F64 | None] = []
    zeros: list[int | None] = []
    for v, line in enumerate(sections["boundaries"][:n_i]):
        if line.strip() == "*":
            bounds.append(None)
            zeros.append(None)
            continue
        b = numbers(line)
        if len(b) != r_i[v] + 1:
            raise ValueError(f"boundaries of {lab_i[v]}: {len(b)} edges for {r_i[v]} bins")
        bounds.append(b)
        z = [j - 1 for j in range(1, len(b)) if len(b) > 2 and b[j - 1] < 0.0 < b[j]]
        zeros.append(z[-1] if z else None)
    rates = numbers(sections["resample_rates"][0])
    tmap: list[tuple[int, int]] = []
    for k, lab in enumerate(lab_t):
        if lab.endswith("(t)"):
            nxt = lab[: -len("(t)")] + "(t+1)"
            if nxt in lab_t:
                tmap.append((k, lab_t.index(nxt)))
    dynamic = [b for _, b in tmap]
    return LincolnModel(
        labels_initial=lab_i,
        parents_initial=par_i,
        r_initial=r_i,
        n_initial=cnt_i,
        order_initial=_topological(par_i, range(n_i)),
        labels_transition=lab_t,
        parents_transition=par_t,
        r_transition=r_t,
        n_transition=cnt_t,
        order_transition=_topological(par_t, dynamic),
        boundaries=tuple(bounds),
        zero_bins=tuple(zeros),
        resample_rates=rates,
        temporal_map=tuple(tmap),
    )


@functools.lru_cache(maxsize=8)
def _load_cached(path: Path) -> LincolnModel:
    return parse_model(path.read_text(encoding="ascii"))


def load_model(path: Path | None = None) -> LincolnModel:
    """The model in ``path`` (default: the shipped ``cor_v1.txt``), parsed once."""
    return _load_cached(Path(path).resolve() if path is not None else MODEL_PATH)


def _column(parents: Sequence[int], r: Sequence[int], x: Sequence[int] | I64) -> int:
    j, stride = 0, 1
    for p in parents:
        j += int(x[p]) * stride
        stride *= r[p]
    return j


def _draw(weights: F64, rng: np.random.Generator) -> int:
    c = np.cumsum(weights)
    return int(np.searchsorted(c, rng.random() * c[-1], side="right"))


# Cumulative counts of each conditional, as Python lists (bisect on a list is an order of
# magnitude quicker than numpy calls on arrays of a few bins): (id of counts array, column).
_CUMULATIVE: dict[tuple[int, int], list[float]] = {}


def _draw_column(counts: F64, j: int, rng: np.random.Generator) -> int:
    """``_draw(counts[:, j], rng)`` (the same bin for the same random number), cached."""
    cum = _cumulative(counts, j)
    return bisect.bisect_right(cum, rng.random() * cum[-1])


def _cumulative(counts: F64, j: int) -> list[float]:
    key = (id(counts), j)
    cum = _CUMULATIVE.get(key)
    if cum is None:
        cum = np.cumsum(counts[:, j]).tolist()
        _CUMULATIVE[key] = cum
    return cum


def sample_initial(
    model: LincolnModel, rng: np.random.Generator, fixed: Mapping[int, int] | None = None
) -> I64:
    """One draw of the initial network: the 0-based bin of every initial variable.
    ``fixed`` presets variables (0-based index -> 0-based bin); only variables whose
    parents are all preset (roots, such as L) may be."""
    fixed = dict(fixed or {})
    for v, b in fixed.items():
        if not 0 <= v < model.n_init:
            raise ValueError(f"fixed: no initial variable {v}")
        if not 0 <= b < model.r_initial[v]:
            raise ValueError(f"fixed: bin {b} out of range for {model.labels_initial[v]}")
        if any(p not in fixed for p in model.parents_initial[v]):
            raise ValueError(f"fixed: {model.labels_initial[v]} has parents not preset")
    x = _sample_initial(model, rng, fixed, {})
    assert x is not None
    return x


def _sample_initial(
    model: LincolnModel,
    rng: np.random.Generator,
    fixed: Mapping[int, int],
    required: Mapping[int, int],
) -> I64 | None:
    """:func:`sample_initial`, abandoned (None) as soon as a variable of ``required`` is
    drawn in another bin than the one required: rejection sampling of the conditional
    distribution, stopped early (the same draws as the whole sample then a check)."""
    x = np.zeros(model.n_init, dtype=np.int64)
    for v in model.order_initial:
        if v in fixed:
            x[v] = fixed[v]
            continue
        j = _column(model.parents_initial[v], model.r_initial, x)
        counts = model.n_initial[v]
        # A configuration never observed (the conditionals come from one data set, but
        # their product reaches combinations it lacks): the first bin, as bn_sample does
        # with the default prior 0 (its select_random of all-zero weights).
        x[v] = _draw_column(counts, j, rng) if _has_counts(counts, j) else 0
        if v in required and x[v] != required[v]:
            return None
    return x


def initial_marginals(model: LincolnModel) -> list[F64]:
    """Expected probabilities of each initial variable's bins: the counts normalised per
    column (a configuration without counts giving its first bin, as :func:`sample_initial`)
    are the conditional tables of the DAG; each marginal is their product summed over all
    other variables (an einsum contraction: exact, without the full joint)."""
    factors: list[F64] = []
    subs: list[list[int]] = []
    for v in range(model.n_init):
        n = model.n_initial[v]
        tot = n.sum(axis=0, keepdims=True)
        c = np.where(tot > 0, n / np.where(tot > 0, tot, 1.0), 0.0)
        c[0, tot[0] <= 0] = 1.0
        ps = model.parents_initial[v]
        shape = (model.r_initial[v], *(model.r_initial[p] for p in ps))
        factors.append(c.reshape(shape, order="F"))
        subs.append([v, *ps])
    out: list[F64] = []
    for v in range(model.n_init):
        keep = {v}  # the descendants' tables sum to 1: only the ancestors' are needed
        stack = list(model.parents_initial[v])
        while stack:
            u = stack.pop()
            if u not in keep:
                keep.add(u)
                stack.extend(model.parents_initial[u])
        args: list[Any] = []
        for u in sorted(keep):
            args += [factors[u], subs[u]]
        m = np.asarray(np.einsum(*args, [v], optimize="greedy"), dtype=float)
        out.append(m / m.sum())
    return out


def _has_counts(counts: F64, j: int) -> bool:
    return _cumulative(counts, j)[-1] > 0.0


def sample_transitions(
    model: LincolnModel,
    rng: np.random.Generator,
    initial: I64,
    required: Mapping[int, int] | None = None,
) -> I64 | None:
    """Bins of the dynamic variables per second: ``(WINDOW_S, n_init)`` array, row t the
    initial-variable bins in force at second t (row 0 = ``initial``). With ``required``
    (initial-variable index -> bin), None as soon as one of them leaves its bin."""
    req = {}
    if required:
        to_init = {b: a for a, b in model.temporal_map}
        req = {v: required[to_init[v]] for v in to_init if to_init[v] in required}
    n_i = model.n_init
    x = np.zeros(len(model.labels_transition), dtype=np.int64)
    x[:n_i] = initial
    for a, b in model.temporal_map:
        x[b] = x[a]
    rows = np.zeros((WINDOW_S, n_i), dtype=np.int64)
    rows[0] = initial
    for t in range(1, WINDOW_S):
        for v in model.order_transition:
            j = _column(model.parents_transition[v], model.r_transition, x)
            counts = model.n_transition[v - n_i]
            if _has_counts(counts, j):
                x[v] = _draw_column(counts, j, rng)
            else:  # never observed: keep the current bin
                x[v] = x[next(a for a, b in model.temporal_map if b == v)]
            if v in req and x[v] != req[v]:
                return None
        for a, b in model.temporal_map:
            x[a] = x[b]
        rows[t] = x[:n_i]
    return rows


def _value(model: LincolnModel, v: int, b: int, rng: np.random.Generator) -> float:
    edges = model.boundaries[v]
    if edges is None:
        return float(b)
    if model.zero_bins[v] == b:
        return 0.0
    return float(edges[b] + (edges[b + 1] - edges[b]) * rng.random())


def dediscretize(
    model: LincolnModel,
    rng: np.random.Generator,
    rows: I64,
    preset: Mapping[int, float] | None = None,
) -> F64:
    """Values (file units) per second from the bins per second, with the within-bin
    resampling of the model's rates. Categorical variables keep their (0-based) bin.
    ``preset``: initial values already drawn within their bins (variable -> value)."""
    out = np.zeros(rows.shape, dtype=float)
    preset = preset or {}
    for v in range(model.n_init):
        rate = float(model.resample_rates[v])
        val = preset[v] if v in preset else _value(model, v, int(rows[0, v]), rng)
        out[0, v] = val
        for t in range(1, rows.shape[0]):
            if rows[t, v] != rows[t - 1, v] or (rate > 0.0 and rng.random() < rate):
                val = _value(model, v, int(rows[t, v]), rng)
            out[t, v] = val
    return out


@dataclass(frozen=True, slots=True)
class _Track:
    """One aircraft's window in its own frame, SI: positions (51, 3) east, north, up,
    headings (51,) clockwise from north, speeds (51,), vertical rates (50,), turn
    rates (50,) per second."""

    pos: F64
    heading: F64
    speed: F64
    vs: F64
    turn: F64


def _integrate(v0: float, accel: float, vs: F64, turn: F64) -> _Track:
    n = len(vs)
    pos = np.zeros((n + 1, 3))
    heading = np.zeros(n + 1)
    speed = np.zeros(n + 1)
    speed[0] = v0
    for t in range(n):
        pos[t + 1, 0] = pos[t, 0] + speed[t] * math.sin(heading[t])
        pos[t + 1, 1] = pos[t, 1] + speed[t] * math.cos(heading[t])
        pos[t + 1, 2] = pos[t, 2] + vs[t]
        heading[t + 1] = heading[t] + turn[t]
        speed[t + 1] = speed[t] + accel
    return _Track(pos=pos, heading=heading, speed=speed, vs=vs, turn=turn)


@dataclass(frozen=True, slots=True, kw_only=True)
class LincolnEncounter:
    aircraft: tuple[AircraftSpec, AircraftSpec]
    hmd_m: float
    vmd_m: float
    tca_s: float  # time of CPA from the run's start
    weight: float = 1.0
    draws: int = 1
    layer: int = 0  # the model's altitude layer (1-based, as the file)
    manoeuvring: bool = False  # a nonzero turn or vertical rate in the window


# The largest turn rate a drawn track may hold: the bank limit's, and no more than the
# flight-plan law (the attractive force, capped at 1.5 m/s^2 by default) can follow, with a
# 20 % margin, so that an unequipped run flies the drawn CPA.
TURN_ACCEL_MPS2 = 0.8 * 1.5
# At airliner speeds that is below the model's smallest non-zero turn-rate bin (0.25 deg/s
# and more): only windows whose turn rates stay in the zero bin are flown (rejected on the
# bins, before the values are drawn within them).
TURN_RATES = ("\\dot \\psi_1", "\\dot \\psi_2")
ACCELERATIONS = ("\\dot v_1", "\\dot v_2")


# Altitude slack of the pre-check: the most a window's vertical rates (the model's
# largest bins, 50 s) or the lead flown back can move an aircraft is larger, but an
# aircraft that far from the altitudes a type flies at its speed is rejected anyway.
PRECHECK_SLACK_M = 3000.0 * FT


def _maybe_flyable(envs: Sequence[Envelope], speed_mps: float, alt_m: float) -> bool:
    """Whether some type could fly ``speed_mps`` somewhere within the slack of ``alt_m``,
    under its ceiling and above the model's scope (a necessary condition of
    :func:`_flyable`, cheap: ISA at two altitudes)."""
    lo_alt, hi_alt = alt_m - PRECHECK_SLACK_M, alt_m + PRECHECK_SLACK_M
    if hi_alt < MIN_ALT_M:
        return False
    for env in envs:
        if lo_alt > env.ceiling_m:
            continue
        # On a 100 m grid, outwards (the slack dwarfs it): cached.
        a = math.floor(max(lo_alt, MIN_ALT_M) / 100.0) * 100.0
        b = math.ceil(min(hi_alt, env.ceiling_m) / 100.0) * 100.0
        lo_a, hi_a = _tas_range_at(env, a)
        lo_b, hi_b = _tas_range_at(env, b)
        if min(lo_a, lo_b) <= speed_mps <= max(hi_a, hi_b):
            return True
    return False


@functools.lru_cache(maxsize=4096)
def _tas_range_at(env: Envelope, alt_m: float) -> tuple[float, float]:
    return tas_range_mps(env, [alt_m])


def _bin_overlaps(model: LincolnModel, v: int, b: int, lo: float, hi: float) -> bool:
    """Whether bin ``b`` of variable ``v`` (file units) meets [lo, hi]."""
    edges = model.boundaries[v]
    if edges is None:
        return True
    return bool(edges[b + 1] >= lo and edges[b] <= hi)


def _flyable(env: Envelope, type_name: str, tr: _Track, alts: F64) -> bool:
    if alts.max() > env.ceiling_m or alts.min() < MIN_ALT_M:
        return False
    lo, hi = tas_range_mps(env, [float(alts.min()), float(alts.max())])
    if not (lo <= tr.speed.min() and tr.speed.max() <= hi):
        return False
    if np.any(tr.vs > env.vs_max_mps) or np.any(tr.vs < env.vs_min_mps):
        return False
    max_turn = np.minimum(G0 * math.tan(env.bank_limit_rad), TURN_ACCEL_MPS2) / tr.speed[:-1]
    if not np.all(np.abs(tr.turn) <= max_turn):
        return False
    # Vertical rates the type holds steadily over the altitudes flown (its measured
    # [performance] table): so that every draw also trims and flies on JSBSim.
    lo_m, hi_m = float(alts.min()), float(alts.max())
    climb, descent = float(tr.vs.max()), float(tr.vs.min())
    return (climb <= 0.0 or vs_ok(type_name, climb, lo_m, hi_m)) and (
        descent >= 0.0 or vs_ok(type_name, descent, lo_m, hi_m)
    )


def _rotate(xy: F64, angle: float) -> F64:
    """Rotate east/north vectors by ``angle`` clockwise (a heading change)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.column_stack([xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c])


def _route(
    pos: F64, heading: F64, speed: float, vs: F64, lead_s: float, after_s: float
) -> tuple[tuple[float, float, float], F64, tuple[Waypoint, ...]]:
    """Start point, the flown-path breakpoints (K, 3) and the route of a window track
    ``pos`` (51, 3) in the run frame. Before the window the aircraft flies its initial
    state straight back (constant heading, speed and vertical rate); after it, straight on
    at the final heading, level. The window is cut into legs of WAYPOINT_STEP_S seconds,
    merged where straight; each leg's waypoint lies one capture radius beyond the leg's
    end on the leg's line, so that the capture (2 NM early) happens at the leg's end."""
    u0 = np.array([math.sin(heading[0]), math.cos(heading[0])])
    start = np.array([*(pos[0, :2] - u0 * speed * lead_s), pos[0, 2] - vs[0] * lead_s])
    ts = list(range(0, WINDOW_S + 1, WAYPOINT_STEP_S))
    brk = [start, pos[0]]
    for t in ts[1:]:
        brk.append(pos[t])
    # merge collinear legs (straight flight)
    pts = [brk[0]]
    for k in range(1, len(brk) - 1):
        d1 = brk[k][:2] - pts[-1][:2]
        d2 = brk[k + 1][:2] - brk[k][:2]
        cross = d1[0] * d2[1] - d1[1] * d2[0]
        r1 = (brk[k][2] - pts[-1][2]) / max(float(np.hypot(*d1)), 1e-9)
        r2 = (brk[k + 1][2] - brk[k][2]) / max(float(np.hypot(*d2)), 1e-9)
        straight = abs(cross) <= 1e-6 * np.hypot(*d1) * np.hypot(*d2) and abs(r1 - r2) < 1e-9
        if not straight:
            pts.append(brk[k])
    pts.append(brk[-1])
    ue = np.array([math.sin(heading[-1]), math.cos(heading[-1])])
    end = np.array([*(pos[-1, :2] + ue * speed * after_s), pos[-1, 2]])
    wps: list[Waypoint] = []
    for k in range(1, len(pts)):
        a, b = pts[k - 1], pts[k]
        d = b[:2] - a[:2]
        length = float(np.hypot(*d))
        u = d / length if length > 0 else ue
        w = b[:2] + u * CAPTURE_M
        wps.append(Waypoint(east_m=float(w[0]), north_m=float(w[1]), alt_m=float(b[2])))
    wps.append(Waypoint(east_m=float(end[0]), north_m=float(end[1]), alt_m=float(end[2])))
    s = (float(start[0]), float(start[1]), float(start[2]))
    return s, np.array(pts), tuple(wps)


def _check_args(
    seed: int,
    types: Sequence[str],
    passive_fraction: float,
    layers: Sequence[int] | None,
    lead_s: float,
    after_s: float,
    max_draws: int,
) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(types, str) or len(types) == 0:
        raise ValueError("types must be a non-empty sequence of aircraft type names")
    if not 0.0 <= passive_fraction <= 1.0:
        raise ValueError(f"passive_fraction must be in [0, 1], got {passive_fraction}")
    if layers is not None and (
        len(layers) == 0 or any(int(v) != v or not 1 <= v <= 5 for v in layers)
    ):
        raise ValueError(f"layers must be a non-empty sequence of 1..5, got {layers!r}")
    if not (math.isfinite(lead_s) and lead_s >= 0.0):
        raise ValueError(f"lead_s must be finite and >= 0, got {lead_s}")
    if not (math.isfinite(after_s) and after_s >= 0.0):
        raise ValueError(f"after_s must be finite and >= 0, got {after_s}")
    if isinstance(max_draws, bool) or not isinstance(max_draws, int) or max_draws < 1:
        raise ValueError(f"max_draws must be a positive integer, got {max_draws!r}")


def lincoln_encounter(
    *,
    seed: int,
    types: Sequence[str],
    passive_fraction: float = 0.0,
    layers: Sequence[int] | None = None,
    lead_s: float = DEFAULT_LEAD_S,
    after_s: float = DEFAULT_AFTER_S,
    max_draws: int = 1000,
    model: LincolnModel | None = None,
) -> LincolnEncounter:
    """One two-aircraft encounter drawn from the correlated model (see the module
    docstring), as scenario aircraft: "AC1" (own, cooperative) passes its CPA at the
    origin at run time ``tca_s = lead_s + 40``; "AC2" the intruder, passive with
    probability ``passive_fraction``. ``layers``: 1-based altitude layers to condition on
    (default: 4 and 5, above FL180). Draws not flyable by any of ``types`` are rejected,
    at most ``max_draws`` of them. Everything random comes from
    ``numpy.random.default_rng(seed)``."""
    _check_args(seed, types, passive_fraction, layers, lead_s, after_s, max_draws)
    try:
        envs = [load_type(t).envelope for t in types]
    except Exception as exc:
        raise ValueError(f"types: {exc}") from None
    m = model if model is not None else load_model()
    rng = np.random.default_rng(seed)
    lay = tuple(sorted(set(int(v) for v in (layers or EN_ROUTE_LAYERS))))
    i_l = m.index("L")
    lw = m.n_initial[i_l][[v - 1 for v in lay], 0]
    if lw.sum() <= 0:
        raise ValueError(f"layers: no counts in the model for {lay}")
    top_m = max(e.ceiling_m for e in envs)
    idx = {k: m.index(k) for k in ("\\chi", "\\beta", "v_1", "v_2", "hmd", "vmd")}
    for k in ("\\dot v_1", "\\dot v_2", "\\dot h_1", "\\dot h_2", "\\dot \\psi_1"):
        idx[k] = m.index(k)
    idx["\\dot \\psi_2"] = m.index("\\dot \\psi_2")
    required = {idx[k]: int(m.zero_bins[idx[k]] or 0) for k in (*ACCELERATIONS, *TURN_RATES)}
    required_turns = {idx[k]: int(m.zero_bins[idx[k]] or 0) for k in TURN_RATES}
    # The slowest and fastest true airspeeds any of the types flies in the layers: a draw
    # whose airspeed bin lies wholly outside is rejected before the transitions (the
    # speed is constant over the window, so it would be rejected after them anyway).
    lo_alt_m = max(MIN_ALT_M, min(LAYER_BANDS_FT[v - 1][0] for v in lay) * FT)
    tas_lo = min(tas_range_mps(e, [lo_alt_m])[0] for e in envs) / KT
    tas_hi = max(tas_range_mps(e, [min(e.ceiling_m, top_m)])[1] for e in envs) / KT
    speed_vars = [idx["v_1"], idx["v_2"]]
    i_vmd = idx["vmd"]
    for draw in range(1, max_draws + 1):
        layer = lay[_draw(lw, rng)]
        # Our aircraft fly one planned speed, and no turn our flight-plan law cannot
        # follow (TURN_ACCEL_MPS2): those bins must stay the zero bins, rejected early.
        bins = _sample_initial(m, rng, {i_l: layer - 1}, required)
        if bins is None:
            continue
        if not all(_bin_overlaps(m, v, int(bins[v]), tas_lo, tas_hi) for v in speed_vars):
            continue
        # The speeds, miss distances and altitudes first: most draws are rejected on
        # them (speed, altitude), before the transitions are sampled. A pre-check only:
        # the whole window is checked below.
        pre = {v: _value(m, v, int(bins[v]), rng) for v in (*speed_vars, i_vmd)}
        lo_ft, hi_ft = LAYER_BANDS_FT[layer - 1]
        hi_ft = min(hi_ft, top_m / FT)
        alt1_m = (lo_ft + (hi_ft - lo_ft) * rng.random()) * FT if hi_ft > lo_ft else math.nan
        vmd_sign = -1.0 if rng.random() < 0.5 else 1.0
        own_heading = 2.0 * math.pi * rng.random()
        passive = rng.random() < passive_fraction
        pick = rng.random(2)
        if not math.isfinite(alt1_m):
            continue
        alt2_m = alt1_m + vmd_sign * pre[i_vmd] * FT
        if not all(
            _maybe_flyable(envs, pre[v] * KT, alt)
            for v, alt in zip(speed_vars, (alt1_m, alt2_m), strict=True)
        ):
            continue
        rows = sample_transitions(m, rng, bins, required_turns)
        if rows is None:
            continue
        val = dediscretize(m, rng, rows, pre)
        tracks = []
        for i in (1, 2):
            tracks.append(
                _integrate(
                    float(val[0, idx[f"v_{i}"]]) * KT,
                    0.0,
                    val[:, idx[f"\\dot h_{i}"]] * FPM,
                    val[:, idx[f"\\dot \\psi_{i}"]] * DEG,
                )
            )
        hmd = float(val[0, idx["hmd"]]) * NM
        vmd = float(val[0, idx["vmd"]]) * FT
        chi = int(bins[idx["\\chi"]])  # 0: front, 1: behind
        beta = float(val[0, idx["\\beta"]]) * DEG
        placed = _place(tracks, own_heading, beta, chi, hmd, alt1_m, alt1_m + vmd_sign * vmd)
        alts = [p[:, 2] for p in placed]
        # altitudes flown, the lead (constant vertical rate) included
        full = [np.append(a, a[0] - tr.vs[0] * lead_s) for a, tr in zip(alts, tracks, strict=True)]
        ok = [
            [k for k, e in enumerate(envs) if _flyable(e, types[k], tr, f)]
            for tr, f in zip(tracks, full, strict=True)
        ]
        if not ok[0] or not ok[1]:
            continue
        specs = []
        for i, (tr, p) in enumerate(zip(tracks, placed, strict=True)):
            hd = tr.heading + (
                own_heading + (beta if i == 1 else 0.0) - tr.heading[TCA_IN_WINDOW_S]
            )
            t_idx = ok[i][min(int(pick[i] * len(ok[i])), len(ok[i]) - 1)]
            start, _, route = _route(p, hd, float(tr.speed[0]), tr.vs, lead_s, after_s)
            pvs = max(MIN_PLANNED_VS_MPS, float(np.max(np.abs(tr.vs))))
            equip = Equipage.PASSIVE if (i == 1 and passive) else Equipage.COOPERATIVE
            specs.append(
                AircraftSpec(
                    aircraft_id=f"AC{i + 1}",
                    type_name=types[t_idx],
                    equipage=equip,
                    address=ADDRESS_BASE + i,
                    pos_m=start,
                    heading_rad=float(np.mod(hd[0], 2.0 * math.pi)),
                    speed_mps=float(tr.speed[0]),
                    vs_mps=float(tr.vs[0]),
                    planned_vs_mps=pvs,
                    route=route,
                )
            )
        a, b = specs[0].pos_m, specs[1].pos_m
        if (
            math.hypot(b[0] - a[0], b[1] - a[1]) < START_SEPARATION_M
            and abs(b[2] - a[2]) < START_VERTICAL_M
        ):
            continue  # a slow closure that would start in conflict (as the parametric set)
        return LincolnEncounter(
            aircraft=(specs[0], specs[1]),
            hmd_m=hmd,
            vmd_m=vmd,
            tca_s=lead_s + TCA_IN_WINDOW_S,
            draws=draw,
            layer=layer,
            manoeuvring=any(bool(np.any(tr.turn != 0.0) or np.any(tr.vs != 0.0)) for tr in tracks),
        )
    raise ValueError(
        f"max_draws: no flyable encounter for types {list(types)} in layers {list(lay)} "
        f"after {max_draws} draws (seed {seed})"
    )


def _place(
    tracks: list[_Track],
    own_heading: float,
    beta: float,
    chi: int,
    hmd: float,
    alt1_m: float,
    alt2_m: float,
) -> list[F64]:
    """Both window tracks in the run frame: own at the origin at TCA with heading
    ``own_heading``, the intruder with heading ``own_heading + beta`` at TCA, ``hmd`` away
    perpendicular to the relative velocity, ahead of own (chi 0) or behind (chi 1)."""
    t = TCA_IN_WINDOW_S
    out = []
    h1 = own_heading
    h2 = own_heading + beta
    for i, (tr, heading_tca) in enumerate(zip(tracks, (h1, h2), strict=True)):
        rel = tr.pos[:, :2] - tr.pos[t, :2]
        xy = _rotate(rel, heading_tca - tr.heading[t])
        z = tr.pos[:, 2] - tr.pos[t, 2] + (alt1_m if i == 0 else alt2_m)
        out.append(np.column_stack([xy, z]))
    v1, v2 = tracks[0].speed[t], tracks[1].speed[t]
    vel1 = v1 * np.array([math.sin(h1), math.cos(h1)])
    vel2 = v2 * np.array([math.sin(h2), math.cos(h2)])
    vr = vel2 - vel1
    nrm = float(np.hypot(*vr))
    if nrm > 1e-9:
        n = np.array([vr[1], -vr[0]]) / nrm
    else:  # no relative motion: any side
        n = np.array([math.cos(h1), -math.sin(h1)])
    ahead = float(n @ np.array([math.sin(h1), math.cos(h1)]))
    if (chi == 0 and ahead < 0.0) or (chi == 1 and ahead >= 0.0):
        n = -n
    out[1][:, :2] += hmd * n
    return out
