"""Each aircraft's own traffic picture: ADS-B-like surveillance with errors, latency, drops
and a limited range, a constant-velocity tracker per intruder, and the own navigation error.

Pure numpy, SI inside (m, s, m/s); no JSBSim, no files. The scenario's ``[surveillance]``
table (acas_fdm/io/scenario_file.py, scenarios/README.md) gives one
:class:`SurveillanceConfig` per aircraft; :class:`Surveillance` turns the true states, once
per logic cycle, into a :class:`Picture`::

    surv = Surveillance(configs, n, seed, cycle_s=scenario.cycle_s)
    for each cycle:
        pic = surv.step(t, true_pos_m, true_vel_mps)   # (N, 3), (N, 3)
        pic.pos_m[i, j]   # receiver i's estimate of aircraft j at t (diagonal: own estimate)
        pic.valid[i, j]   # i holds a live track of j

    batch = Surveillance.batch(configs_per_scenario, n, seeds, cycle_s=cycle_s)  # as run_batch
    pics = batch.step(t, pos_m, vel_mps)  # (B, N, 3) in; pics.pos_m (B, N, N, 3) ...
    batch.keep(rows)                      # the scenarios still flying

**Whose property is what** (one config per aircraft holds both roles; an aircraft's
``surveillance`` override changes both of its roles):

- *transmitter* (aircraft j, what it broadcasts): ``nacp`` / ``position_sigma_m``,
  ``nacv`` / ``velocity_sigma_mps``, ``altitude_sigma_m``, ``vertical_rate_sigma_mps``,
  ``correlation_s``, ``update_s``. NACp and NACv describe the transmitter's navigation
  source, so the errors of a broadcast are the transmitter's: every receiver sees the same
  error in the same message.
- *receiver* (aircraft i, its link and tracker): ``latency_s``, ``drop_probability``,
  ``range_m``, ``coast_s``, ``warmup_s``, ``track_accel_psd_m2ps3``.
- *own navigation* (aircraft i's estimate of itself, the diagonal of the picture):
  ``own_source`` and ``own_*_sigma_*``.

**Accuracy classes** (RTCA DO-260B, *MOPS for 1090 MHz Extended Squitter ADS-B and TIS-B*,
the NACp and NACv definitions; the same tables are in ICAO Doc 9871). NACp bounds the
horizontal position error: the Estimated Position Uncertainty (EPU), a 95 % radial bound::

    NACp  11: < 3 m    10: < 10 m    9: < 30 m    8: < 0.05 NM (92.6 m)
           7: < 0.1 NM  6: < 0.3 NM  5: < 0.5 NM  4: < 1 NM  3: < 2 NM  2: < 4 NM  1: < 10 NM

NACv bounds the velocity error, 95 %: horizontal (radial) and vertical (geometric rate)::

    NACv  4: < 0.3 m/s, 0.46 m/s (1.5 ft/s)    3: < 1 m/s, 1.52 m/s (5 ft/s)
          2: < 3 m/s, 4.57 m/s (15 ft/s)       1: < 10 m/s, 15.24 m/s (50 ft/s)

(class 0, "unknown or worse", is not accepted). **Conversion**: the bound is taken as the
actual 95 % value (the worst accuracy the class allows). For a circular 2-D Gaussian with
per-axis sigma, the radial error is Rayleigh, ``P(r < r95) = 1 - exp(-r95^2 / (2 sigma^2))
= 0.95`` gives ``r95 = sqrt(2 ln 20) sigma = 2.448 sigma``: the per-axis (east, north) sigma
is ``bound / 2.448``. A vertical bound is 1-D: ``sigma = bound / 1.960``.

Vertical position: ADS-B broadcasts barometric altitude in 25 ft steps (Mode C's
quantisation: 100 ft; ADS-B's: 25 ft). When ``nacp`` is given and ``altitude_sigma_m``
is not, the altitude error is that quantisation's standard deviation, ``25 ft / sqrt(12)``
= 2.2 m (a uniform error over one step); otherwise ``altitude_sigma_m`` (default 0).

**Explicit sigmas or classes**: one table gives ``nacp`` or ``position_sigma_m``, not both
(an error: ambiguous); likewise ``nacv`` or ``velocity_sigma_mps``. An aircraft's override
that names either of a pair replaces the inherited one (``nacp = 8`` at scenario level,
``position_sigma_m = 5`` on one aircraft: that aircraft broadcasts 5 m).

**Error model**: first-order Gauss-Markov per transmitter, per component (east, north, up,
v_east, v_north, v_up): ``e(t2) = phi e(t1) + sqrt(1 - phi^2) sigma w``, ``phi =
exp(-(t2 - t1) / correlation_s)``, stationary with standard deviation sigma
(``correlation_s = 0``: white, a new error every message). GNSS errors are correlated over
minutes, which is why it matters: a slowly drifting error is not averaged away by the
tracker. Own navigation: ``own_source = "independent"`` (default) draws its own
Gauss-Markov error with the ``own_*`` sigmas; ``"broadcast"`` makes the own estimate carry
the very error the aircraft broadcasts (one navigation source feeds both, as on an airliner
whose ADS-B Out comes from its own GNSS/FMS): then both aircraft of a pair see nearly the
same relative geometry, which helps the symmetrical coordination.

**Messages**: every transmitter broadcasts every ``update_s`` from its own phase offset
(drawn per aircraft), each message carrying the position and velocity at its time of
applicability plus the error. Each receiver drops it independently with
``drop_probability``, does not hear it beyond ``range_m`` (3-D distance at the message
time) and gets it ``latency_s`` after its time of applicability. The truth between two
calls of :meth:`Surveillance.step` is the cubic Hermite interpolation of the two calls'
positions and velocities (exact for a constant acceleration); before the first call, the
aircraft are taken to have flown at constant velocity, and the messages of the last
``warmup_s`` (plus one latency and one broadcast period) are already received: the tracks
exist, converged, when the scenario starts.

**Tracker**: a constant-velocity Kalman filter per receiver and intruder, hand-written in
numpy and vectorised over all (i, j) pairs; the three axes are independent, so each holds a
2x2 covariance in closed form (no filterpy: it filters one target at a time in Python, and
its matrices would be 6x6 where 2x2 per axis suffice). A Kalman filter rather than an
alpha-beta tracker because the measurement intervals are irregular (phases, drops) and the
measurement accuracy differs per transmitter: the filter computes the right gain for each
interval and each NACp/NACv, where an alpha-beta tracker's fixed gains assume a fixed rate
and one accuracy. ADS-B measures velocity as well as position, so the measurement is the
full state (H = I); R is the transmitter's declared sigmas (as a receiver reads them from
the NAC fields); the process noise is a continuous white acceleration of power spectral
density ``track_accel_psd_m2ps3`` (Bar-Shalom's CWNA model). The filter takes the errors as
white: time-correlated errors (``correlation_s``) are followed, not averaged away, only as
far as that noise lets the positions pull the track; velocities far more accurate than
positions (NACv 4 beside NACp 7) make the track lean on the integrated velocity.
Each message is filtered at its time of applicability (latency is compensated by
extrapolation) and the picture is the track extrapolated to the cycle's time along its
velocity, over latency and drops alike. A track with no message received for longer than
``coast_s`` is invalid. A transmitter with zero errors gives a track that *is* its last
message (the filter's gain is the identity), so latency alone is compensated exactly for
a constant-velocity intruder.

**Perfect mode is exact**: a transmitter with zero errors and ``update_s <= cycle_s`` seen
by a receiver with no latency, no drops and unlimited range is seen at its true state,
bit for bit (``pos_m[i, j] == true_pos_m[j]`` exactly); own estimates with zero own
errors are the true state. When every aircraft is perfect, :meth:`Surveillance.step` returns the
truth without running anything (the outputs stay byte-identical to flying without
surveillance).

**Randomness**: deterministic per seed, from a counter-based hash (splitmix64) of (seed,
role, aircraft index, receiver index, message number) rather than sequential numpy
Generators: a drop of message k of j at receiver i is the same whatever the other aircraft
do, so adding an aircraft, or changing another one's update rate, reshuffles nobody else's
errors or drops (with numpy Generators that would take one generator per pair). One
exception: the history before the first call spans the scenario's longest ``warmup_s`` plus
``latency_s``, so an added aircraft with a longer one shifts everybody's first message.
A scenario flown in a batch gets exactly the numbers it gets alone.

Not modelled: NIC/SIL integrity, TIS-B/ADS-R rebroadcasts, message decoding (the
message is a state with a time of applicability), wrong or missing NAC declarations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]
B = NDArray[np.bool_]

NM_M = 1852.0
FT_M = 0.3048

# DO-260B NACp: 95 % horizontal position bound (EPU), m.
NACP_EPU_M: dict[int, float] = {
    11: 3.0,
    10: 10.0,
    9: 30.0,
    8: 0.05 * NM_M,
    7: 0.1 * NM_M,
    6: 0.3 * NM_M,
    5: 0.5 * NM_M,
    4: 1.0 * NM_M,
    3: 2.0 * NM_M,
    2: 4.0 * NM_M,
    1: 10.0 * NM_M,
}
# DO-260B NACv: 95 % horizontal velocity bound, m/s, and vertical (geometric rate), m/s.
NACV_HORIZONTAL_MPS: dict[int, float] = {4: 0.3, 3: 1.0, 2: 3.0, 1: 10.0}
NACV_VERTICAL_MPS: dict[int, float] = {4: 1.5 * FT_M, 3: 5.0 * FT_M, 2: 15.0 * FT_M, 1: 50.0 * FT_M}
R95_PER_SIGMA_2D = math.sqrt(2.0 * math.log(20.0))  # 2.4477: circular 2-D Gaussian
R95_PER_SIGMA_1D = 1.959964  # two-sided 95 % of a 1-D Gaussian
ALTITUDE_QUANTUM_M = 25.0 * FT_M  # ADS-B barometric altitude step
QUANTISATION_SIGMA_M = ALTITUDE_QUANTUM_M / math.sqrt(12.0)  # 2.2 m

DEFAULT_UPDATE_S = 1.0
DEFAULT_COAST_S = 10.0
DEFAULT_WARMUP_S = 60.0
DEFAULT_TRACK_ACCEL_PSD_M2PS3 = 1.0


class OwnSource(Enum):
    INDEPENDENT = "independent"  # own navigation error: its own process, own_* sigmas
    BROADCAST = "broadcast"  # own estimate carries the error the aircraft broadcasts


def nacp_sigma_m(nacp: int) -> float:
    """Per-axis horizontal position sigma (m) of a NACp class (EPU / 2.448)."""
    return NACP_EPU_M[nacp] / R95_PER_SIGMA_2D


def nacv_sigma_mps(nacv: int) -> float:
    """Per-axis horizontal velocity sigma (m/s) of a NACv class (bound / 2.448)."""
    return NACV_HORIZONTAL_MPS[nacv] / R95_PER_SIGMA_2D


def nacv_vertical_sigma_mps(nacv: int) -> float:
    """Vertical rate sigma (m/s) of a NACv class (bound / 1.960)."""
    return NACV_VERTICAL_MPS[nacv] / R95_PER_SIGMA_1D


@dataclass(frozen=True, slots=True, kw_only=True)
class SurveillanceConfig:
    """One aircraft's surveillance, as transmitter, receiver and own navigation (SI).

    Every default is perfect but ``update_s`` (1 s), so an empty ``[surveillance]`` table
    changes nothing when the cycle is 1 s or longer. ``None`` for the accuracy fields means
    "not given": see the properties for what is used.
    """

    # transmitter
    nacp: int | None = None
    nacv: int | None = None
    position_sigma_m: float | None = None  # per horizontal axis
    velocity_sigma_mps: float | None = None  # per horizontal axis
    altitude_sigma_m: float | None = None
    vertical_rate_sigma_mps: float | None = None
    correlation_s: float = 0.0  # Gauss-Markov time constant; 0: white
    update_s: float = DEFAULT_UPDATE_S  # broadcast period
    # receiver
    latency_s: float = 0.0
    drop_probability: float = 0.0
    range_m: float = math.inf
    coast_s: float = DEFAULT_COAST_S
    warmup_s: float = DEFAULT_WARMUP_S
    track_accel_psd_m2ps3: float = DEFAULT_TRACK_ACCEL_PSD_M2PS3
    # own navigation
    own_source: OwnSource = OwnSource.INDEPENDENT
    own_position_sigma_m: float = 0.0
    own_velocity_sigma_mps: float = 0.0
    own_altitude_sigma_m: float = 0.0
    own_vertical_rate_sigma_mps: float = 0.0

    def __post_init__(self) -> None:
        if self.nacp is not None and self.position_sigma_m is not None:
            raise ValueError("give nacp or position_sigma_m, not both")
        if self.nacv is not None and self.velocity_sigma_mps is not None:
            raise ValueError("give nacv or velocity_sigma_mps, not both")
        if self.nacp is not None and self.nacp not in NACP_EPU_M:
            raise ValueError(f"nacp must be in [1, 11], got {self.nacp}")
        if self.nacv is not None and self.nacv not in NACV_HORIZONTAL_MPS:
            raise ValueError(f"nacv must be in [1, 4], got {self.nacv}")
        for name in (
            "position_sigma_m",
            "velocity_sigma_mps",
            "altitude_sigma_m",
            "vertical_rate_sigma_mps",
            "correlation_s",
            "latency_s",
            "coast_s",
            "warmup_s",
            "track_accel_psd_m2ps3",
            "own_position_sigma_m",
            "own_velocity_sigma_mps",
            "own_altitude_sigma_m",
            "own_vertical_rate_sigma_mps",
        ):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v}")
        if not (math.isfinite(self.update_s) and self.update_s > 0.0):
            raise ValueError(f"update_s must be > 0, got {self.update_s}")
        if not 0.0 <= self.drop_probability <= 1.0:
            raise ValueError(f"drop_probability must be in [0, 1], got {self.drop_probability}")
        if not self.range_m > 0.0:
            raise ValueError(f"range_m must be > 0, got {self.range_m}")
        if self.own_source is OwnSource.BROADCAST and self.own_sigmas != (0.0, 0.0, 0.0, 0.0):
            raise ValueError("own_source 'broadcast' takes no own_* sigmas")

    @property
    def horizontal_sigma_m(self) -> float:
        if self.nacp is not None:
            return nacp_sigma_m(self.nacp)
        return self.position_sigma_m or 0.0

    @property
    def horizontal_velocity_sigma_mps(self) -> float:
        if self.nacv is not None:
            return nacv_sigma_mps(self.nacv)
        return self.velocity_sigma_mps or 0.0

    @property
    def vertical_sigma_m(self) -> float:
        if self.altitude_sigma_m is not None:
            return self.altitude_sigma_m
        return QUANTISATION_SIGMA_M if self.nacp is not None else 0.0

    @property
    def vertical_velocity_sigma_mps(self) -> float:
        if self.vertical_rate_sigma_mps is not None:
            return self.vertical_rate_sigma_mps
        return nacv_vertical_sigma_mps(self.nacv) if self.nacv is not None else 0.0

    @property
    def broadcast_sigmas(self) -> tuple[float, float, float, float, float, float]:
        """Sigmas of a broadcast's errors: east, north, up (m), v_east, v_north, v_up (m/s)."""
        h, v = self.horizontal_sigma_m, self.horizontal_velocity_sigma_mps
        return (h, h, self.vertical_sigma_m, v, v, self.vertical_velocity_sigma_mps)

    @property
    def own_sigmas(self) -> tuple[float, float, float, float]:
        return (
            self.own_position_sigma_m,
            self.own_velocity_sigma_mps,
            self.own_altitude_sigma_m,
            self.own_vertical_rate_sigma_mps,
        )

    def exact_transmitter(self, cycle_s: float) -> bool:
        """Broadcasts the truth at least once a cycle: its receivers may see the truth."""
        return self.update_s <= cycle_s and not any(self.broadcast_sigmas)

    @property
    def exact_receiver(self) -> bool:
        """Receives every message at once, at any range."""
        return self.latency_s == 0.0 and self.drop_probability == 0.0 and self.range_m == math.inf

    @property
    def exact_own(self) -> bool:
        """Its own estimate is its true state."""
        if self.own_source is OwnSource.BROADCAST:
            return not any(self.broadcast_sigmas)
        return not any(self.own_sigmas)

    def is_perfect(self, cycle_s: float) -> bool:
        """Seen and seeing exactly at this logic cycle: the truth, bit for bit."""
        return self.exact_transmitter(cycle_s) and self.exact_receiver and self.exact_own


@dataclass(frozen=True, slots=True, kw_only=True)
class Picture:
    """What every aircraft believes at one time (SI, simulation frame); shapes below are of
    one scenario, a batch's have a leading scenario axis (B, ...).

    ``pos_m[i, j]``, ``vel_mps[i, j]``: receiver i's estimate of aircraft j, extrapolated to
    the time of the call; the diagonal is each aircraft's own estimate (``own_pos_m``).
    ``valid[i, j]``: i holds a live track of j (diagonal True); where False, ``pos_m`` and
    ``vel_mps`` are NaN. ``age_s[i, j]``: time since the track's last message's time of
    applicability (0 on the diagonal and for exact pairs).
    """

    time_s: float
    own_pos_m: F64  # (N, 3)
    own_vel_mps: F64  # (N, 3)
    pos_m: F64  # (N, N, 3)
    vel_mps: F64  # (N, N, 3)
    valid: B  # (N, N)
    age_s: F64  # (N, N)

    def scenario(self, b: int) -> Picture:
        """Scenario ``b``'s picture, out of a batch's."""
        return Picture(
            time_s=self.time_s,
            own_pos_m=self.own_pos_m[b],
            own_vel_mps=self.own_vel_mps[b],
            pos_m=self.pos_m[b],
            vel_mps=self.vel_mps[b],
            valid=self.valid[b],
            age_s=self.age_s[b],
        )

    def relative_pos_m(self) -> F64:
        """(..., N, N, 3): ``[i, j]`` = j's position relative to i, as i sees both."""
        return self.pos_m - self.own_pos_m[..., :, None, :]

    def relative_vel_mps(self) -> F64:
        """(..., N, N, 3): ``[i, j]`` = j's velocity relative to i, as i sees both."""
        return self.vel_mps - self.own_vel_mps[..., :, None, :]


# ---------------------------------------------------------------------------------------
# Counter-based random numbers (splitmix64 finaliser chained over the keys)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
U64 = NDArray[np.uint64]

ROLE_PHASE = 1
ROLE_BROADCAST = 2
ROLE_DROP = 3
ROLE_OWN = 4
ROLE_OWN_BROADCAST = 5


def _mix(x: U64) -> U64:
    """splitmix64's step and finaliser (uint64 wrap-around is intended)."""
    x = x + _GOLDEN
    x = (x ^ (x >> np.uint64(30))) * _M1
    x = (x ^ (x >> np.uint64(27))) * _M2
    return x ^ (x >> np.uint64(31))


def _prefix(seed: ArrayLike, role: int) -> U64:
    """The hash of (seed, role): seeds may be an array (one per scenario of a batch)."""
    with np.errstate(over="ignore"):
        h = _mix(np.atleast_1d(np.asarray(seed, dtype=np.uint64)))
        return _mix(h ^ np.uint64(role))


def _hash(prefix: U64, *keys: ArrayLike) -> U64:
    with np.errstate(over="ignore"):
        h = prefix
        for k in keys:
            h = _mix(h ^ np.asarray(k, dtype=np.int64).astype(np.uint64))
        return h


def _to_unit(h: U64) -> F64:
    return ((h >> np.uint64(11)).astype(np.float64) + 0.5) * (1.0 / 9007199254740992.0)


_COMPONENTS = np.arange(1, 7, dtype=np.uint64)


def _normals6(h: U64) -> F64:
    with np.errstate(over="ignore"):
        u = _to_unit(_mix(h[..., None] ^ _COMPONENTS))  # (..., 6)
    u1, u2 = u[..., 0::2], u[..., 1::2]
    r = np.sqrt(-2.0 * np.log(u1))
    angle = 2.0 * np.pi * u2
    return np.concatenate([r * np.cos(angle), r * np.sin(angle)], axis=-1)


def uniform(seed: int, role: int, *keys: ArrayLike) -> F64:
    """Uniform in (0, 1), one per element of the broadcast keys, deterministic."""
    return _to_unit(_hash(_prefix(seed, role), *keys))


def normals6(seed: int, role: int, *keys: ArrayLike) -> F64:
    """Six independent standard normals per element of the keys: shape (..., 6) (Box-Muller
    on pairs of uniforms hashed from the keys and the component number)."""
    return _normals6(_hash(_prefix(seed, role), *keys))


# ---------------------------------------------------------------------------------------
# The surveillance model. Inside, every array has a leading batch axis (scenarios flown
# together, as acas_fdm.simulation.run_batch does); one scenario is a batch of one.


@dataclass(slots=True)
class _Slot:
    """At most one message per transmitter, generated in one pass; pending deliveries."""

    time_s: F64  # (B, N) time of applicability per transmitter
    z: F64  # (B, N, 6) measured position and velocity
    deliver_s: F64  # (B, N, N) [b, i, j]: when receiver i gets j's message
    pending: B  # (B, N, N): to be delivered to i (heard, not dropped, not yet delivered)

    def rows(self, rows: NDArray[np.intp]) -> _Slot:
        return _Slot(self.time_s[rows], self.z[rows], self.deliver_s[rows], self.pending[rows])


def _per_aircraft(
    configs: SurveillanceConfig | Sequence[SurveillanceConfig] | None, n: int
) -> tuple[SurveillanceConfig, ...]:
    if configs is None:
        return (SurveillanceConfig(),) * n
    if isinstance(configs, SurveillanceConfig):
        return (configs,) * n
    out = tuple(configs)
    if len(out) != n:
        raise ValueError(f"expected {n} surveillance configs, got {len(out)}")
    return out


Configs = SurveillanceConfig | Sequence[SurveillanceConfig] | None

# Per-aircraft arrays (B, N, ...) and per-scenario arrays (B, ...) that keep() subsets.
_ROWS = (
    "sigma",
    "own_sigma",
    "own_from_broadcast",
    "correlation_s",
    "update_s",
    "latency_s",
    "drop_probability",
    "range_m",
    "coast_s",
    "warmup_s",
    "q",
    "exact_pair",
    "exact_own",
    "phase_s",
    "seeds",
    "_p_broadcast",
    "_p_drop",
    "_p_own",
    "_p_own_broadcast",
    "_t_prev",
    "_p_prev",
    "_v_prev",
    "_next_s",
    "_count",
    "_tx_u",
    "_tx_t",
    "_own_u",
    "_own_t",
    "_trk_pos",
    "_trk_vel",
    "_trk_ppp",
    "_trk_ppv",
    "_trk_pvv",
    "_trk_time_s",
    "_trk_received_s",
    "_trk_has",
)


class Surveillance:
    """Every receiver's tracks of every transmitter, and every aircraft's own estimate.

    ``configs``: one per aircraft (or one for all, or None: perfect); ``n``: the number of
    aircraft; ``seed``: the scenario's; ``cycle_s``: the logic cycle, which decides whether
    ``update_s`` is fast enough for the exact path
    (:meth:`SurveillanceConfig.exact_transmitter`). Call :meth:`step` once per cycle with
    increasing times (the cycle need not be regular). :meth:`batch` flies several scenarios
    of n aircraft at once (true states (B, N, 3), pictures with a leading B axis), each with
    exactly the numbers it would get alone; :meth:`keep` drops finished ones.
    """

    def __init__(self, configs: Configs, n: int, seed: int, *, cycle_s: float) -> None:
        self._setup([_per_aircraft(configs, n)], n, [seed], cycle_s, batched=False)

    @classmethod
    def batch(
        cls, configs: Sequence[Configs], n: int, seeds: Sequence[int], *, cycle_s: float
    ) -> Surveillance:
        """Scenarios b = 0..B-1 of n aircraft each, ``configs[b]`` and ``seeds[b]``."""
        if len(configs) != len(seeds):
            raise ValueError(f"expected one seed per scenario, got {len(seeds)}/{len(configs)}")
        obj = cls.__new__(cls)
        obj._setup([_per_aircraft(c, n) for c in configs], n, seeds, cycle_s, batched=True)
        return obj

    def _setup(
        self,
        cfg: list[tuple[SurveillanceConfig, ...]],
        n: int,
        seeds: Sequence[int],
        cycle_s: float,
        *,
        batched: bool,
    ) -> None:
        self.n = n
        self.batched = batched
        self.cycle_s = cycle_s
        self.configs = tuple(cfg)
        nb = len(cfg)
        idx = np.arange(n)
        self._idx = idx

        def per(get: Callable[[SurveillanceConfig], object], dtype: type = float) -> NDArray[Any]:
            return np.array([[get(c) for c in row] for row in cfg], dtype=dtype).reshape(nb, n)

        self.sigma = np.array([[c.broadcast_sigmas for c in row] for row in cfg], dtype=float)
        self.sigma = self.sigma.reshape(nb, n, 6)
        own = np.array([[c.own_sigmas for c in row] for row in cfg], dtype=float)
        # (east, north, up, v_east, v_north, v_up)
        self.own_sigma = own.reshape(nb, n, 4)[..., [0, 0, 2, 1, 1, 3]]
        self.own_from_broadcast = per(lambda c: c.own_source is OwnSource.BROADCAST, bool)
        self.correlation_s = per(lambda c: c.correlation_s)
        self.update_s = per(lambda c: c.update_s)
        self.latency_s = per(lambda c: c.latency_s)
        self.drop_probability = per(lambda c: c.drop_probability)
        self.range_m = per(lambda c: c.range_m)
        self.coast_s = per(lambda c: c.coast_s)
        self.warmup_s = per(lambda c: c.warmup_s)
        self.q = per(lambda c: c.track_accel_psd_m2ps3)
        tx = per(lambda c: c.exact_transmitter(cycle_s), bool)
        rx = per(lambda c: c.exact_receiver, bool)
        self.exact_pair = rx[:, :, None] & tx[:, None, :]  # (B, N, N)
        self.exact_own = per(lambda c: c.exact_own, bool)
        self.perfect = bool(self.exact_pair.all() and self.exact_own.all())
        self.seeds = np.array(seeds, dtype=np.uint64).reshape(nb)
        self.phase_s = self.update_s * _to_unit(
            _hash(_prefix(self.seeds, ROLE_PHASE)[:, None], idx[None, :])
        )  # [0, update_s)
        self._p_broadcast = _prefix(self.seeds, ROLE_BROADCAST)
        self._p_drop = _prefix(self.seeds, ROLE_DROP)
        self._p_own = _prefix(self.seeds, ROLE_OWN)
        self._p_own_broadcast = _prefix(self.seeds, ROLE_OWN_BROADCAST)
        # State: set on the first step.
        self._started = False
        self._t_last = -math.inf
        self._t0 = math.nan
        self._steps = 0
        self._t_prev = np.zeros(nb)
        self._p_prev = np.zeros((nb, n, 3))
        self._v_prev = np.zeros((nb, n, 3))
        self._next_s = np.zeros((nb, n))
        self._count = np.zeros((nb, n), dtype=np.int64)  # messages generated per transmitter
        self._tx_u = np.zeros((nb, n, 6))  # unit-variance Gauss-Markov state per transmitter
        self._tx_t = np.full((nb, n), np.nan)  # its time (NaN: not drawn yet)
        self._own_u = np.zeros((nb, n, 6))
        self._own_t = np.full((nb, n), np.nan)
        self._trk_pos = np.full((nb, n, n, 3), np.nan)  # state at _trk_time_s
        self._trk_vel = np.full((nb, n, n, 3), np.nan)
        self._trk_ppp = np.zeros((nb, n, n, 3))  # covariance per axis: position-position,
        self._trk_ppv = np.zeros((nb, n, n, 3))  # position-velocity,
        self._trk_pvv = np.zeros((nb, n, n, 3))  # velocity-velocity
        self._trk_time_s = np.full((nb, n, n), np.nan)  # time of applicability of the state
        self._trk_received_s = np.full((nb, n, n), -np.inf)  # last reception
        self._trk_has = np.zeros((nb, n, n), dtype=bool)
        self._slots: list[_Slot] = []
        self.limited_range = bool(np.isfinite(self.range_m).any())

    def keep(self, rows: ArrayLike) -> None:
        """Keep only the scenarios ``rows`` (indices into the current batch), in that order."""
        r = np.asarray(rows, dtype=np.intp)
        for name in _ROWS:
            setattr(self, name, getattr(self, name)[r])
        self._slots = [s.rows(r) for s in self._slots]
        self.configs = tuple(self.configs[i] for i in r)

    # -- the cycle --------------------------------------------------------------------

    def step(self, time_s: float, true_pos_m: ArrayLike, true_vel_mps: ArrayLike) -> Picture:
        """The picture at ``time_s`` given the true states now ((N, 3) each; (B, N, 3) for
        a batch)."""
        t = float(time_s)
        pos = np.asarray(true_pos_m, dtype=float)
        vel = np.asarray(true_vel_mps, dtype=float)
        shape = (len(self.seeds), self.n, 3) if self.batched else (self.n, 3)
        if pos.shape != shape or vel.shape != shape:
            raise ValueError(f"expected true states of shape {shape}, got {pos.shape}")
        if t <= self._t_last:
            raise ValueError(f"times must increase: {t} after {self._t_last}")
        self._t_last = t
        if not self.batched:
            pos, vel = pos[None], vel[None]
        if self.perfect:
            pic = _truth_picture(t, pos, vel)
        else:
            if not self._started:
                self._start(t, pos, vel)
            self._generate(t, pos, vel)
            self._deliver(t)
            own_err = self._own_errors(t)
            self._t_prev = np.full(len(self.seeds), t)
            self._p_prev, self._v_prev = pos.copy(), vel.copy()
            self._steps += 1
            pic = self._picture(t, pos, vel, own_err)
        return pic if self.batched else pic.scenario(0)

    def _start(self, t: float, pos: F64, vel: F64) -> None:
        """Before the first call: constant velocity, broadcasts already flowing."""
        self._started = True
        self._t0 = t
        # per scenario: the longest warm-up and latency of its aircraft, plus one period
        history_s = np.max(self.warmup_s + self.latency_s, axis=1, keepdims=True) + self.update_s
        # first message time per transmitter: in (t - history, t - history + update]
        self._next_s = t - history_s + self.phase_s
        earliest = t - np.max(history_s, axis=1)  # (B,)
        self._t_prev = earliest
        self._p_prev = pos - vel * (t - earliest)[:, None, None]
        self._v_prev = vel.copy()

    def _truth_tx(self, t_s: F64, t: float, pos: F64, vel: F64) -> tuple[F64, F64]:
        """True state of each transmitter j at its time ``t_s[b, j]``: (B, N, 3) each, by
        cubic Hermite interpolation between the previous call and this one (exact for a
        constant acceleration)."""
        h = (t - self._t_prev)[:, None]
        s = ((t_s - self._t_prev[:, None]) / h)[..., None]
        return _hermite(s, t_s == t, h[..., None], self._p_prev, self._v_prev, pos, vel)

    def _truth_all(self, t_s: F64, t: float, pos: F64, vel: F64) -> F64:
        """True positions of every aircraft at each transmitter's time: (B, N_tx, N, 3)."""
        h = (t - self._t_prev)[:, None]
        s = ((t_s - self._t_prev[:, None]) / h)[..., None, None]
        at_end = np.broadcast_to((t_s == t)[..., None], (*t_s.shape, self.n))
        p, _ = _hermite(
            s,
            at_end,
            h[..., None, None],
            self._p_prev[:, None],
            self._v_prev[:, None],
            pos[:, None],
            vel[:, None],
        )
        return p

    def _advance(self, u: F64, t_u: F64, t_s: F64, w: F64, which: B) -> None:
        """Gauss-Markov step of the unit states ``u`` (in place) to ``t_s`` for ``which``."""
        first = which & np.isnan(t_u)
        dt = np.where(first, 0.0, t_s - np.where(np.isnan(t_u), 0.0, t_u))
        with np.errstate(divide="ignore", invalid="ignore"):
            phi = np.where(self.correlation_s > 0.0, np.exp(-dt / self.correlation_s), 0.0)
        new = phi[..., None] * u + np.sqrt(1.0 - phi * phi)[..., None] * w
        new = np.where(first[..., None], w, new)
        u[which] = new[which]
        t_u[which] = t_s[which]

    def _generate(self, t: float, pos: F64, vel: F64) -> None:
        """Every broadcast with a time of applicability up to ``t``: errors, reception."""
        n = self.n
        idx = self._idx
        off = ~np.eye(n, dtype=bool)
        any_drop = bool((self.drop_probability > 0.0).any())
        while True:
            m = self._next_s <= t  # (B, N)
            if not m.any():
                break
            tm = np.where(m, self._next_s, t)
            tx_p, tx_v = self._truth_tx(tm, t, pos, vel)
            w = _normals6(_hash(self._p_broadcast[:, None], idx[None, :], self._count))
            self._advance(self._tx_u, self._tx_t, tm, w, m)
            z = np.concatenate([tx_p, tx_v], axis=-1) + self.sigma * self._tx_u
            # receiver i hears j's message if in range (at the message time) and not dropped
            pending = m[:, None, :] & off
            if self.limited_range:
                everyone = self._truth_all(tm, t, pos, vel)  # (B, tx j, aircraft, 3)
                dist = np.linalg.norm(everyone - tx_p[:, :, None, :], axis=-1)
                pending &= np.swapaxes(dist, 1, 2) <= self.range_m[:, :, None]
            if any_drop:
                u = _to_unit(
                    _hash(
                        self._p_drop[:, None, None],
                        idx[None, :, None],
                        idx[None, None, :],
                        self._count[:, None, :],
                    )
                )
                pending &= u >= self.drop_probability[:, :, None]
            # before the first call, each receiver takes only its own warm-up's worth
            since = self._t0 - (self.warmup_s + self.latency_s)[:, :, None]
            pending &= tm[:, None, :] > since - self.update_s[:, None, :]
            if pending.any():
                self._slots.append(
                    _Slot(
                        time_s=tm,
                        z=z,
                        deliver_s=tm[:, None, :] + self.latency_s[:, :, None],
                        pending=pending,
                    )
                )
            self._next_s = np.where(m, self._next_s + self.update_s, self._next_s)
            self._count = self._count + m

    def _deliver(self, t: float) -> None:
        """Filter every message delivered by ``t``, in order, into the tracks."""
        kept = []
        for slot in self._slots:
            now = slot.pending & (slot.deliver_s <= t)
            if now.any():
                self._update(now, slot)
                slot.pending = slot.pending & ~now
            if slot.pending.any():
                kept.append(slot)
        self._slots = kept

    def _update(self, now: B, slot: _Slot) -> None:
        """Kalman update of the tracks ``now`` ((B, N, N) mask) with the slot's messages
        (dense over all pairs: cheaper in numpy than gathering the pairs)."""
        zp, zv = slot.z[:, None, :, :3], slot.z[:, None, :, 3:]
        rp = (self.sigma[..., :3] ** 2)[:, None]
        rv = (self.sigma[..., 3:] ** 2)[:, None]
        tm = slot.time_s[:, None, :]
        new = ~self._trk_has
        dt = np.where(new, 0.0, tm - np.where(new, tm, self._trk_time_s))[..., None]
        q = self.q[:, :, None, None]
        x, v = self._trk_pos, self._trk_vel
        a, b, c = self._trk_ppp, self._trk_ppv, self._trk_pvv
        # predict: continuous white-noise acceleration of spectral density q (a full-rank
        # process noise: a piecewise-constant one would let exact velocity measurements pin
        # the position and the filter would stop listening to positions)
        with np.errstate(invalid="ignore"):
            xp = x + v * dt
        dt2 = dt * dt
        a = a + 2.0 * dt * b + dt2 * c + q * dt2 * dt / 3.0
        b = b + dt * c + q * dt2 / 2.0
        c = c + q * dt
        # update, measurement = full state, R = diag(rp, rv) per axis
        s00, s01, s11 = a + rp, b, c + rv
        det = s00 * s11 - s01 * s01
        ok = det > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            i00 = np.where(ok, s11 / det, 0.0)
            i01 = np.where(ok, -s01 / det, 0.0)
            i11 = np.where(ok, s00 / det, 0.0)
        k00, k01 = a * i00 + b * i01, a * i01 + b * i11
        k10, k11 = b * i00 + c * i01, b * i01 + c * i11
        with np.errstate(invalid="ignore"):
            y0, y1 = zp - xp, zv - v
            x_new = xp + k00 * y0 + k01 * y1
            v_new = v + k10 * y0 + k11 * y1
        a_new = (1.0 - k00) * a - k01 * b
        b_new = 0.5 * (((1.0 - k00) * b - k01 * c) + (-k10 * a + (1.0 - k11) * b))
        c_new = -k10 * b + (1.0 - k11) * c
        # exact measurements (both sigmas 0), new tracks and degenerate cases take z
        take = ((rp == 0.0) & (rv == 0.0)) | ~ok | new[..., None]
        m = now[..., None]
        self._trk_pos = np.where(m, np.where(take, zp, x_new), self._trk_pos)
        self._trk_vel = np.where(m, np.where(take, zv, v_new), self._trk_vel)
        self._trk_ppp = np.where(m, np.where(take, rp, a_new), self._trk_ppp)
        self._trk_ppv = np.where(m, np.where(take, 0.0, b_new), self._trk_ppv)
        self._trk_pvv = np.where(m, np.where(take, rv, c_new), self._trk_pvv)
        self._trk_time_s = np.where(now, tm, self._trk_time_s)
        self._trk_received_s = np.where(now, slot.deliver_s, self._trk_received_s)
        self._trk_has = self._trk_has | now

    def _own_errors(self, t: float) -> F64:
        """(B, N, 6) own navigation errors at ``t``."""
        ts = np.full(self._next_s.shape, t)
        out = np.zeros(self.sigma.shape)
        ind = ~self.own_from_broadcast & (self.own_sigma != 0.0).any(axis=-1)
        if ind.any():
            w = _normals6(_hash(self._p_own[:, None], self._idx[None, :], self._steps))
            self._advance(self._own_u, self._own_t, ts, w, ind)
            out[ind] = (self.own_sigma * self._own_u)[ind]
        brd = self.own_from_broadcast
        if brd.any():
            w = _normals6(_hash(self._p_own_broadcast[:, None], self._idx[None, :], self._steps))
            self._advance(self._tx_u, self._tx_t, ts, w, brd)
            out[brd] = (self.sigma * self._tx_u)[brd]
        return out

    def _picture(self, t: float, pos: F64, vel: F64, own_err: F64) -> Picture:
        n = self.n
        age = t - self._trk_time_s
        valid = self._trk_has & (t - self._trk_received_s <= self.coast_s[:, :, None])
        est_p = self._trk_pos + self._trk_vel * age[..., None]
        est_p = np.where(valid[..., None], est_p, np.nan)
        est_v = np.where(valid[..., None], self._trk_vel, np.nan)
        age = np.where(valid, age, np.nan)
        exact = self.exact_pair
        if exact.any():
            est_p = np.where(exact[..., None], pos[:, None, :, :], est_p)
            est_v = np.where(exact[..., None], vel[:, None, :, :], est_v)
            valid = valid | exact
            age = np.where(exact, 0.0, age)
        eo = self.exact_own[..., None]
        own_p = np.where(eo, pos, pos + own_err[..., :3])
        own_v = np.where(eo, vel, vel + own_err[..., 3:])
        d = np.arange(n)
        est_p[:, d, d] = own_p
        est_v[:, d, d] = own_v
        valid[:, d, d] = True
        age[:, d, d] = 0.0
        return Picture(
            time_s=t,
            own_pos_m=own_p,
            own_vel_mps=own_v,
            pos_m=est_p,
            vel_mps=est_v,
            valid=valid,
            age_s=age,
        )


def _hermite(s: F64, at_end: B, h: F64, p0: F64, v0: F64, p1: F64, v1: F64) -> tuple[F64, F64]:
    """Cubic Hermite interpolation at the fractions ``s`` of an interval of length ``h``
    from (p0, v0) to (p1, v1); exactly (p1, v1) where ``at_end``."""
    s2 = s * s
    s3 = s2 * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    p = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
    d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s
    v = (d00 * p0 + d01 * p1) / h + d10 * v0 + d11 * v1
    end = at_end[..., None]
    return np.where(end, p1, p), np.where(end, v1, v)


def _truth_picture(t: float, pos: F64, vel: F64) -> Picture:
    nb, n = pos.shape[:2]
    return Picture(
        time_s=t,
        own_pos_m=pos.copy(),
        own_vel_mps=vel.copy(),
        pos_m=np.broadcast_to(pos[:, None], (nb, n, n, 3)).copy(),
        vel_mps=np.broadcast_to(vel[:, None], (nb, n, n, 3)).copy(),
        valid=np.ones((nb, n, n), dtype=bool),
        age_s=np.zeros((nb, n, n)),
    )


# ---------------------------------------------------------------------------------------
# Symmetry under noise: incompatible manoeuvres of cooperative pairs


def horizontal_sense(pair_force: ArrayLike, rel_pos_m: ArrayLike, min_mps2: float = 1e-6) -> F64:
    """(..., N, N) sign of i's lateral force on account of j relative to i's line of sight:
    +1 when ``F_ij`` points to the right of the line of sight from i to j (along
    ``l_ij = r_ij x z``, ``r_ij`` = j relative to i as i sees it), -1 left, 0 when the
    lateral component is below ``min_mps2`` (no horizontal manoeuvre)."""
    f = np.asarray(pair_force, dtype=float)
    r = np.asarray(rel_pos_m, dtype=float)
    lat = np.stack([r[..., 1], -r[..., 0]], axis=-1)  # r x z, horizontal
    norm = np.linalg.norm(lat, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        comp = np.where(norm > 0.0, np.sum(f[..., :2] * lat, axis=-1) / norm, 0.0)
    return np.where(np.abs(comp) > min_mps2, np.sign(comp), 0.0)


def vertical_sense(pair_force: ArrayLike, min_mps2: float = 1e-6) -> F64:
    """(..., N, N) sign of the vertical component of ``F_ij``: +1 up, -1 down, 0 below
    ``min_mps2``."""
    fz = np.asarray(pair_force, dtype=float)[..., 2]
    return np.where(np.abs(fz) > min_mps2, np.sign(fz), 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class Incompatible:
    """Pairs whose two cooperative aircraft chose incompatible manoeuvres, (..., N, N)
    symmetric, diagonal False; ``any`` is their union. ``pairs()`` counts each pair once."""

    horizontal: B
    vertical: B

    @property
    def any(self) -> B:
        return self.horizontal | self.vertical

    def pairs(self) -> NDArray[np.int64]:
        """Number of incompatible pairs (i < j), per leading batch index."""
        upper = np.triu(np.ones(self.horizontal.shape[-2:], dtype=bool), 1)
        return np.asarray(np.sum(self.any & upper, axis=(-2, -1)), dtype=np.int64)


def incompatible_senses(
    sense_h: ArrayLike, sense_v: ArrayLike | None, cooperative: ArrayLike
) -> Incompatible:
    """Flag the cooperative pairs whose chosen senses do not separate them.

    ``sense_h[..., i, j]``: receiver i's horizontal sense against j relative to its own line
    of sight (:func:`horizontal_sense`: +1 right of the line of sight to j, -1 left, 0 none);
    ``sense_v[..., i, j]``: i's vertical sense (+1 climb, -1 descend, 0 none), or None.

    Definitions (both aircraft of the pair cooperative, both senses non-zero):

    - **horizontal**: compatible when both move to the same side of their own line of sight
      to the other (both right, the paper's roundabout, or both left): the two lateral
      forces are then opposite. Incompatible when one goes right and the other left of its
      line of sight (``sense_h[i, j] * sense_h[j, i] < 0``): both move the same way in the
      world, towards where the other is going (in a head-on: both turn towards each other).
    - **vertical**: incompatible when both climb or both descend
      (``sense_v[i, j] * sense_v[j, i] > 0``): the vertical forces are not opposite.

    A zero sense (no manoeuvre in that plane, e.g. a level-off answered by the other's
    opposite force, or a passive intruder) is never incompatible.
    """
    sh = np.asarray(sense_h, dtype=float)
    coop = np.asarray(cooperative, dtype=bool)
    both = coop[..., :, None] & coop[..., None, :]
    n = sh.shape[-1]
    off = ~np.eye(n, dtype=bool)
    horizontal = (sh * np.swapaxes(sh, -1, -2) < 0.0) & both & off
    if sense_v is None:
        vertical = np.zeros_like(horizontal)
    else:
        sv = np.asarray(sense_v, dtype=float)
        vertical = (sv * np.swapaxes(sv, -1, -2) > 0.0) & both & off
    return Incompatible(horizontal=horizontal, vertical=vertical)
