"""The validated scenario: what a scenario file (or a generator) describes, SI inside.

Parsing and validation of TOML files live in :mod:`acas_fdm.io.scenario_file`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

from acas_fdm.logic.params import LogicParams
from acas_fdm.surveillance import SurveillanceConfig
from acas_fdm.wind import Wind


class Equipage(Enum):
    COOPERATIVE = "cooperative"  # flies the same SFF logic
    PASSIVE = "passive"  # follows its flight plan, does not avoid


class Model(Enum):
    JSBSIM = "jsbsim"
    POINTMASS = "pointmass"


@dataclass(frozen=True, slots=True, kw_only=True)
class Waypoint:
    """A flight-plan point: east, north (m) in the simulation frame, altitude (m)."""

    east_m: float
    north_m: float
    alt_m: float


@dataclass(frozen=True, slots=True, kw_only=True)
class AircraftSpec:
    aircraft_id: str
    type_name: str
    equipage: Equipage
    address: int  # 24-bit ICAO address, as ADS-B broadcasts it
    pos_m: tuple[float, float, float]  # east, north, altitude at start
    heading_rad: float  # true, clockwise from north
    speed_mps: float  # true airspeed at start and planned speed (no wind)
    vs_mps: float  # vertical speed at start
    planned_vs_mps: float  # magnitude of the planned climb/descent rate
    route: tuple[Waypoint, ...]
    # its own [surveillance] table merged over the scenario's (None: the scenario's)
    surveillance: SurveillanceConfig | None = None


class ReportFormat(Enum):
    CSV = "csv"  # trajectory.csv, events.csv
    PARQUET = "parquet"  # trajectory.parquet, events.parquet (pyarrow)


@dataclass(frozen=True, slots=True, kw_only=True)
class OutputOptions:
    """What the reports hold (``[output]``): the trajectory every ``trajectory_every_s``
    (None: every cycle; a multiple of the cycle), in CSV or Parquet files."""

    trajectory_every_s: float | None = None
    format: ReportFormat = ReportFormat.CSV


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    name: str
    description: str = ""
    source: Path | None = None
    ref_lat_deg: float = 45.0
    ref_lon_deg: float = 2.0
    duration_s: float = 1200.0
    cycle_s: float = 1.0
    seed: int = 0
    model: Model = Model.JSBSIM
    logic: LogicParams = field(default_factory=LogicParams)
    aircraft: tuple[AircraftSpec, ...] = ()
    weight: float = 1.0  # of this encounter in a set (importance sampling); 1 otherwise
    notes: str = ""  # what a generator drew (e.g. the CPA of an encounter)
    # [surveillance] (None: perfect, every aircraft sees the truth); per-aircraft
    # overrides are on the AircraftSpec; surveillance_configs() resolves both
    surveillance: SurveillanceConfig | None = None
    wind: Wind | None = None  # [wind]: the air mass's motion (None: still air)
    output: OutputOptions = field(default_factory=OutputOptions)

    @property
    def n(self) -> int:
        return len(self.aircraft)

    def surveillance_configs(self) -> tuple[SurveillanceConfig, ...] | None:
        """One surveillance config per aircraft (its override, else the scenario's, else
        perfect), or None when no [surveillance] table is given anywhere."""
        if self.surveillance is None and all(a.surveillance is None for a in self.aircraft):
            return None
        base = self.surveillance if self.surveillance is not None else SurveillanceConfig()
        return tuple(base if a.surveillance is None else a.surveillance for a in self.aircraft)
