"""JSBSim 6-DOF dynamics: one ``FGFDMExec`` per aircraft, flown by the autopilot in ``autopilot/``.

The inner loops (bank hold with a roll-rate limit, vertical-speed hold, autothrottle on true
airspeed) are JSBSim ``<system>`` components running at the model rate; Python writes three
setpoints per aircraft per cycle (``acas/bank-cmd-rad``, ``acas/vs-cmd-fps``,
``acas/tas-cmd-kts``) and reads the state once at the end of the cycle.

JSBSim cannot add a system to a loaded model, so each (type, envelope) gets a generated copy
of the stock aircraft XML that includes the filled-in autopilot template; the copies live in a
temporary folder owned by the process (never inside the installed ``jsbsim`` package) and are
removed by :meth:`JSBSimDynamics.close`. The stock engines are read from the package.

Facts this module relies on (jsbsim 1.3.3, measured): initial conditions must be written in
the order latitude, longitude, altitude, speed, heading, flight-path angle, then ``run_ic``;
the trim succeeds with the engines off, so they are started first; the gear starts down; the
stock 737 opens a telnet server at ``run_ic`` unless ``disable_input`` is called (the copies
also drop every ``<input>``/``<output>`` element); writing a missing property creates it, so
every name written is checked against the catalogue after loading.

Wind (:meth:`JSBSimDynamics.set_wind`) is JSBSim's own atmosphere wind,
``atmosphere/wind-north-fps`` / ``wind-east-fps`` / ``wind-down-fps``: the velocity of the air
in the aircraft's local north-east-down frame (a positive north value moves the air towards
north; JSBSim's airspeed is ``|v_ground - wind|``: measured, tests/test_wind.py). It is
written for every aircraft before every cycle, the scenario's wind at its altitude, its
direction turned from the simulation frame into the local one (as the start headings are),
horizontal there. The start is trimmed in that wind: ``run_ic`` resets the atmosphere wind
to the initial condition's, so the IC carries it (``ic/vw-mag-fps`` its speed, then
``ic/vw-dir-deg`` where the air moves *towards*, checked on ``ic/vw-north-fps`` /
``ic/vw-east-fps`` after writing; setting them keeps the IC's ground velocity, so
the ground velocity is then set to the air velocity plus the wind with ``ic/vn-fps`` /
``ic/ve-fps``; ``ic/vt-kts`` is written with the IC wind at zero, as its setter mixes the
wind's sign up in jsbsim 1.3.3).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import shutil
import string
import tempfile
import threading
import weakref
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from acas_fdm.aircraft import PROJECT_ROOT, load_type
from acas_fdm.dynamics.base import (
    F64,
    DynamicsError,
    Envelope,
    FleetState,
    InitialState,
    Setpoints,
)
from acas_fdm.geo import LocalFrame, enu_rotation
from acas_fdm.units import FT, KT
from acas_fdm.wind import WIND_EAST, WIND_NORTH, Wind

if TYPE_CHECKING:
    from jsbsim import FGPropertyManager, FGPropertyNode

os.environ.setdefault("JSBSIM_DEBUG", "0")  # no banner, before the first FGFDMExec

AUTOPILOT_TEMPLATE = PROJECT_ROOT / "autopilot" / "acas_autopilot.xml"
SYSTEM_NAME = "acas_autopilot"
MODEL_RATE_HZ = 120.0
FPS = FT  # metres per second per foot-per-second
# The vertical-speed reference accelerates at this fraction of the envelope's vertical
# acceleration limit, leaving room for the loop's own overshoot.
VS_REF_ACCEL_FRACTION = 0.8
# The autothrottle sees at most this speed error: a large speed change is flown at a bounded
# thrust change (the guidance rate-limits the speed target within the envelope).
TAS_ERR_MAX_KT = 5.0

# The autopilot channels run every EXECRATE_* model steps (JSBSim's channel execrate): the
# attitude loops at 60 Hz, the autothrottle at 30 Hz. Each component costs about 50 ns per
# run; the loops' crossovers (< 5 rad/s) do not notice the extra sample delay (margins.py
# includes it).
EXECRATE_ATTITUDE = 2
EXECRATE_SPEED = 4

# Autopilot gains every [autopilot] table must give (unit in the name, see the template).
GAIN_KEYS = (
    "roll_ff_norm_per_rad",
    "roll_kp_norm_per_rad",
    "roll_kd_norm_per_rad_per_s",
    "vs_kp_norm_per_fps",
    "vs_ki_norm_per_ft",
    "pitch_kd_norm_per_rad_per_s",
    "pitch_ff_norm_per_g",
    "speed_kp_norm_per_kt",
    "speed_ki_norm_per_kt_s",
    "prefilter_gain_per_s",
)

# Properties written by this module (checked against the catalogue after loading).
P_ENGAGE = "acas/ap-engage"
P_TRIGGER = "acas/ap-integrator-trigger"
P_BANK_CMD = "acas/bank-cmd-rad"
P_VS_CMD = "acas/vs-cmd-fps"
P_TAS_CMD = "acas/tas-cmd-kts"
P_VS_TRIM = "acas/vs-trim-fps"
P_THROTTLE_TRIM = "acas/throttle-trim-norm"
IC_ORDER = (
    "ic/lat-geod-rad",
    "ic/long-gc-rad",
    "ic/h-sl-ft",
    "ic/vt-kts",
    "ic/psi-true-rad",
    "ic/gamma-rad",
)
# The atmosphere wind written every cycle, and the IC's wind (see the module docstring).
P_WIND_NED = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
IC_WIND = ("ic/vw-dir-deg", "ic/vw-mag-fps", "ic/vn-fps", "ic/ve-fps")
WRITTEN = (
    *IC_ORDER,
    *P_WIND_NED,
    *IC_WIND,
    "propulsion/set-running",
    "gear/gear-cmd-norm",
    "gear/gear-pos-norm",
    "fcs/aileron-cmd-norm",
    "fcs/rudder-cmd-norm",
    "fcs/elevator-cmd-norm",
    P_ENGAGE,
    P_TRIGGER,
    P_BANK_CMD,
    P_VS_CMD,
    P_TAS_CMD,
    P_VS_TRIM,
    P_THROTTLE_TRIM,
)

# Properties the autopilot system reads (must exist in the model) and the FCS inputs it drives
# (the stock FCS must read them, or the system's output would silently create a dead one).
READ_BY_AUTOPILOT = (
    "attitude/phi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/h-dot-fps",
    "velocities/vtrue-kts",
)
DRIVEN_FCS_INPUTS = ("fcs/roll-trim-cmd-norm", "fcs/elevator-cmd-norm")

# Raw state read at the end of every cycle, in JSBSim units; one row per aircraft.
RAW_PROPS = (
    "position/lat-geod-rad",
    "position/long-gc-rad",
    "position/geod-alt-ft",
    "velocities/ecef-x-fps",
    "velocities/ecef-y-fps",
    "velocities/ecef-z-fps",
    "velocities/h-dot-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "forces/load-factor",
    "velocities/vc-kts",
    "velocities/mach",
    "velocities/vtrue-kts",
    "fcs/throttle-pos-norm[0]",
    "aero/beta-rad",
)
RAW_INDEX = {name: i for i, name in enumerate(RAW_PROPS)}

# Trim acceptance (checked after the trim, before engaging the autopilot).
TRIM_FULL = 1  # FGTrim mode tFull, what simulation/do_simple_trim = 1 runs
TRIM_TAS_TOL_KT = 1.0
TRIM_ALT_TOL_FT = 10.0
TRIM_HEADING_TOL_RAD = math.radians(0.5)
TRIM_VS_TOL_FPS = 1.0
TRIM_THROTTLE_MIN = 0.0
TRIM_THROTTLE_MAX = 0.995


_THREAD = threading.local()


def quiet_logger() -> Any:
    """Install (once per thread, JSBSim's loggers are thread-local) a logger that keeps
    JSBSim's messages instead of printing them; returns it (``.records``: recent messages)."""
    logger = getattr(_THREAD, "logger", None)
    if logger is not None:
        return logger
    import jsbsim

    class QuietLogger(jsbsim.FGLogger):
        def __init__(self) -> None:
            super().__init__()
            self.records: deque[str] = deque(maxlen=20)
            self._parts: list[str] = []

        def set_level(self, level: Any) -> None:
            self._parts = []

        def file_location(self, filename: str, line: int) -> None:
            pass

        def message(self, message: str) -> None:
            self._parts.append(message)

        def format(self, format: Any) -> None:
            pass

        def flush(self) -> None:
            text = "".join(self._parts).strip()
            if text:
                self.records.append(text)
            self._parts = []

        def take(self) -> list[str]:
            """Every message since the last call, the record being built included."""
            self.flush()
            out = list(self.records)
            self.records.clear()
            return out

    logger = QuietLogger()
    jsbsim.set_logger(logger)
    _THREAD.logger = logger
    return logger


def jsbsim_root() -> Path:
    """Root of the data shipped with the installed jsbsim package (aircraft/, engine/)."""
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def autopilot_gains(type_name: str) -> dict[str, float]:
    """The type's ``[autopilot]`` gains, every key of :data:`GAIN_KEYS` required."""
    ap = load_type(type_name).autopilot
    missing = [k for k in GAIN_KEYS if k not in ap]
    unknown = [k for k in ap if k not in GAIN_KEYS]
    if missing or unknown:
        raise DynamicsError(
            f"{type_name}: [autopilot] table: missing {missing}, unknown {unknown};"
            f" expected exactly {list(GAIN_KEYS)}"
        )
    return {k: float(ap[k]) for k in GAIN_KEYS}


def tas_for_mach(mach: float, alt_m: float) -> float:
    """True airspeed [m/s] of a Mach number in the standard atmosphere (troposphere and the
    isothermal layer above it, geopotential altitude), as JSBSim's default atmosphere."""
    r_earth_m = 6356766.0
    h_geopot_m = r_earth_m * alt_m / (r_earth_m + alt_m)
    temp_k = 288.15 - 0.0065 * min(h_geopot_m, 11000.0)
    return mach * math.sqrt(1.4 * 287.05287 * temp_k)


def _fmt(x: float) -> str:
    return repr(float(x))


def render_autopilot(gains: dict[str, float], envelope: Envelope, n_engines: int) -> str:
    """The autopilot template with the gains and the envelope limits in JSBSim units."""
    values = {k: _fmt(v) for k, v in gains.items()}
    values.update(
        roll_ff_plus_kp_norm_per_rad=_fmt(
            gains["roll_ff_norm_per_rad"] + gains["roll_kp_norm_per_rad"]
        ),
        tas_err_max_kts=_fmt(TAS_ERR_MAX_KT),
        execrate_attitude=str(EXECRATE_ATTITUDE),
        execrate_speed=str(EXECRATE_SPEED),
        bank_limit_rad=_fmt(envelope.bank_limit_rad),
        roll_rate_rad_s=_fmt(envelope.roll_rate_rad_s),
        vert_accel_max_fps2=_fmt(VS_REF_ACCEL_FRACTION * envelope.vert_accel_max_mps2 / FPS),
        throttle_outputs="\n".join(
            f"      <output>fcs/throttle-cmd-norm[{i}]</output>" for i in range(n_engines)
        ),
    )
    return string.Template(AUTOPILOT_TEMPLATE.read_text()).substitute(values)


_IO_ELEMENT = re.compile(r"<(input|output)\b[^>]*?(/>|>.*?</\1>)", re.DOTALL)
_COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)


def _top_level_io_removed(xml: str) -> str:
    """Drop the <input port=...> / <output ...> elements that open sockets or files.

    Only elements with attributes are top-level I/O directives; component <input>x</input>
    lines of the FCS have none and are kept."""

    def repl(m: re.Match[str]) -> str:
        head = m.group(0).split(">", 1)[0]
        return "" if re.match(r"<(input|output)\s+\w+=", head) else m.group(0)

    return _IO_ELEMENT.sub(repl, xml)


def _count_engines(xml: str) -> int:
    return len(re.findall(r"<engine\s+file=", _COMMENT.sub("", xml)))


class ModelFolder:
    """Generated aircraft/ and systems/ folders, one model per (type, envelope)."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="acas-fdm-jsbsim-"))
        # Removed at remove(), or when garbage-collected, or at interpreter exit.
        self._cleanup = weakref.finalize(self, shutil.rmtree, str(self.root), True)
        self.aircraft_dir = self.root / "aircraft"
        self.systems_dir = self.root / "systems"
        self.aircraft_dir.mkdir()
        self.systems_dir.mkdir()
        self.engine_dir = jsbsim_root() / "engine"
        self._models: dict[tuple[str, Envelope, bool], str] = {}

    def model_for(self, type_name: str, envelope: Envelope, autopilot: bool = True) -> str:
        """Name of the generated model; ``autopilot=False``: the stock aircraft without the
        autopilot system (the bare plant, for the linearisation)."""
        key = (type_name, envelope, autopilot)
        name = self._models.get(key)
        if name is not None:
            return name
        ac_type = load_type(type_name)
        stock = jsbsim_root() / "aircraft" / ac_type.jsbsim_model / f"{ac_type.jsbsim_model}.xml"
        if not stock.is_file():
            raise DynamicsError(f"{type_name}: JSBSim model {ac_type.jsbsim_model!r} not found")
        xml = stock.read_text()
        for prop in DRIVEN_FCS_INPUTS:
            if not re.search(rf"<input>\s*-?{re.escape(prop)}\s*</input>", _COMMENT.sub("", xml)):
                raise DynamicsError(
                    f"{type_name}: the FCS of JSBSim model {ac_type.jsbsim_model!r} does not"
                    f" read {prop}, which the autopilot drives"
                )
        gains = autopilot_gains(type_name)
        name = f"acas_{len(self._models)}_{re.sub(r'[^A-Za-z0-9]', '_', ac_type.jsbsim_model)}"
        system = f"{SYSTEM_NAME}_{len(self._models)}"
        sys_xml = render_autopilot(gains, envelope, _count_engines(xml))
        (self.systems_dir / f"{system}.xml").write_text(sys_xml)
        xml = _top_level_io_removed(xml)
        if "<flight_control" not in xml:
            raise DynamicsError(f"{type_name}: model has no <flight_control> section")
        if autopilot:
            xml = xml.replace(
                "<flight_control", f'<system file="{system}"/>\n    <flight_control', 1
            )
        folder = self.aircraft_dir / name
        folder.mkdir()
        (folder / f"{name}.xml").write_text(xml)
        self._models[key] = name
        return name

    def remove(self) -> None:
        self._cleanup()


@dataclass(frozen=True, slots=True, kw_only=True)
class AircraftStart:
    """Start of one aircraft in JSBSim terms (geodetic, SI)."""

    aircraft_id: str
    type_name: str
    lat_rad: float
    lon_rad: float
    alt_m: float
    heading_rad: float
    tas_mps: float
    vs_mps: float
    # Wind at the start (north, east, down, ft/s; the air's velocity), trimmed in.
    wind_ned_fps: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _catalogue(fdm: Any) -> set[str]:
    names = set()
    for entry in fdm.get_property_catalog():
        names.add(entry.split(" ")[0])
    return names


def _node(pm: FGPropertyManager, path: str) -> FGPropertyNode:
    node = pm.get_node(path)
    if node is None:
        raise DynamicsError(f"JSBSim property {path!r} does not exist")
    return node


def _base_name(prop: str) -> str:
    return prop.replace("[0]", "")


class JSBSimAircraft:
    """One FGFDMExec and its cached property nodes; the unit the workers own."""

    def __init__(
        self,
        start: AircraftStart,
        envelope: Envelope,
        folder: ModelFolder,
        rate_hz: float,
        *,
        autopilot: bool = True,
    ) -> None:
        import jsbsim

        self.start = start
        self.envelope = envelope
        self.autopilot = autopilot
        self._log = quiet_logger()
        model = folder.model_for(start.type_name, envelope, autopilot)
        fdm = jsbsim.FGFDMExec(str(folder.root))
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(folder.aircraft_dir))
        fdm.set_engine_path(str(folder.engine_dir))
        fdm.set_systems_path(str(folder.systems_dir))
        if not fdm.load_model(model):
            raise DynamicsError(f"{start.type_name}: JSBSim failed to load the generated model")
        fdm.disable_input()
        fdm.disable_output()
        fdm.set_dt(1.0 / rate_hz)
        self.fdm = fdm
        known = _catalogue(fdm)
        n_eng = int(fdm.get_propulsion().get_num_engines())
        throttles = [f"fcs/throttle-cmd-norm[{i}]" for i in range(n_eng)]
        written = [p for p in WRITTEN if autopilot or not p.startswith("acas/")]
        checked = (*written, *throttles, *RAW_PROPS, *READ_BY_AUTOPILOT)
        missing = [p for p in checked if _base_name(p) not in known]
        if missing:
            raise DynamicsError(
                f"{start.type_name}: properties missing from the loaded model: {missing}"
            )
        pm = fdm.get_property_manager()
        self._nodes = {p: _node(pm, p) for p in (*written, *RAW_PROPS)}
        self._raw_nodes = [self._nodes[p] for p in RAW_PROPS]
        if autopilot:
            self._bank = self._nodes[P_BANK_CMD]
            self._vs = self._nodes[P_VS_CMD]
            self._tas = self._nodes[P_TAS_CMD]
        self._throttles = [_node(pm, p) for p in throttles]
        self.n_engines = n_eng

    def _set(self, prop: str, value: float) -> None:
        self._nodes[prop].set_double_value(float(value))

    def _set_ap(self, prop: str, value: float) -> None:
        if self.autopilot:
            self._set(prop, value)

    def _get(self, prop: str) -> float:
        return float(self._nodes[prop].get_double_value())

    def _run_ic(self, h_sl_ft: float) -> None:
        s = self.start
        tas_kt = s.tas_mps / KT
        gamma = math.asin(max(-1.0, min(1.0, s.vs_mps / max(s.tas_mps, 1.0))))
        wn, we, _ = s.wind_ned_fps
        windy = wn != 0.0 or we != 0.0
        if windy:
            self._set("ic/vw-mag-fps", 0.0)  # the speed setter below in still air
        for prop, value in zip(
            IC_ORDER, (s.lat_rad, s.lon_rad, h_sl_ft, tas_kt, s.heading_rad, gamma), strict=True
        ):
            self._set(prop, value)
        if windy:
            # Speed first: the direction setter turns the IC's wind vector (none in calm).
            # ic/vw-dir-deg is where the air moves *towards* (measured; checked here).
            self._set("ic/vw-mag-fps", math.hypot(wn, we))
            self._set("ic/vw-dir-deg", math.degrees(math.atan2(we, wn)) % 360.0)
            got = (self.fdm["ic/vw-north-fps"], self.fdm["ic/vw-east-fps"])
            if not (
                math.isclose(got[0], wn, abs_tol=1e-6) and math.isclose(got[1], we, abs_tol=1e-6)
            ):
                raise DynamicsError(
                    f"{self.where()}: JSBSim's IC wind came out {got} ft/s, not {(wn, we)}"
                )
            # Ground velocity = air velocity (the true airspeed along the heading) + wind.
            air_h_fps = s.tas_mps / FPS * math.cos(gamma)
            self._set("ic/vn-fps", air_h_fps * math.cos(s.heading_rad) + wn)
            self._set("ic/ve-fps", air_h_fps * math.sin(s.heading_rad) + we)
        if not self.fdm.run_ic():
            raise DynamicsError(f"{self.where()}: JSBSim run_ic failed")

    def where(self) -> str:
        s = self.start
        mach = self._get("velocities/mach")
        return f"{s.type_name} {s.aircraft_id} at FL{s.alt_m / FT / 100.0:03.0f} M{mach:.2f}"

    def cannot_trim(self, reason: str) -> DynamicsError:
        s = self.start
        return DynamicsError(
            f"{s.type_name} cannot trim at FL{s.alt_m / FT / 100.0:03.0f}"
            f" M{self._get('velocities/mach'):.2f} (aircraft {s.aircraft_id}: {reason})"
        )

    def reset(self) -> F64:
        """IC, engines running, gear up, trim, checks, autopilot engaged; the raw state."""
        import jsbsim

        s = self.start
        self._set_ap(P_ENGAGE, 0.0)
        self._set_ap(P_TRIGGER, -1.0)
        alt_ft = s.alt_m / FT
        self._run_ic(alt_ft)
        # ic/h-sl-ft is above the local sea-level radius; the frame uses geodetic altitude.
        self._run_ic(alt_ft + (self._get("ic/h-sl-ft") - self._get("position/geod-alt-ft")))
        self._set("propulsion/set-running", -1.0)
        self._set("gear/gear-cmd-norm", 0.0)
        self._set("gear/gear-pos-norm", 0.0)
        for prop in ("fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm", "fcs/elevator-cmd-norm"):
            self._set(prop, 0.0)
        # The trim trims the aircraft with its (integrator-free) autopilot holding these.
        self._set_ap(P_VS_TRIM, s.vs_mps / FPS)
        self._set_ap(P_VS_CMD, s.vs_mps / FPS)
        self._set_ap(P_BANK_CMD, 0.0)
        self._log.take()
        try:
            # Not through the property node: a C++ exception thrown inside a property
            # setter cannot reach Python and aborts the process; do_trim translates it.
            self.fdm.do_trim(TRIM_FULL)
        except jsbsim.TrimFailureError:
            said = "; ".join(r.removeprefix("Sorry, ") for r in self._log.take())
            raise self.cannot_trim("trim failed" + (f": {said}" if said else "")) from None
        self._check_trim()
        thr = float(self._throttles[0].get_double_value())
        tas_kt = self._get("velocities/vtrue-kts")
        vs_fps = self._get("velocities/h-dot-fps")
        self._set_ap(P_THROTTLE_TRIM, thr)
        self._set_ap(P_VS_TRIM, vs_fps)
        self._set_ap(P_TAS_CMD, tas_kt)
        self._set_ap(P_VS_CMD, vs_fps)
        self._set_ap(P_BANK_CMD, 0.0)
        self._set_ap(P_ENGAGE, 1.0)
        self._set_ap(P_TRIGGER, 0.0)
        return self.raw()

    def _check_trim(self) -> None:
        s = self.start
        tas_err_kt = self._get("velocities/vtrue-kts") - s.tas_mps / KT
        alt_err_ft = self._get("position/geod-alt-ft") - s.alt_m / FT
        psi_err = math.remainder(self._get("attitude/psi-rad") - s.heading_rad, 2.0 * math.pi)
        vs_err_fps = self._get("velocities/h-dot-fps") - s.vs_mps / FPS
        thr = [float(n.get_double_value()) for n in self._throttles]
        if abs(tas_err_kt) > TRIM_TAS_TOL_KT:
            raise self.cannot_trim(f"airspeed off by {tas_err_kt:+.1f} kt")
        if abs(alt_err_ft) > TRIM_ALT_TOL_FT:
            raise self.cannot_trim(f"altitude off by {alt_err_ft:+.0f} ft")
        if abs(psi_err) > TRIM_HEADING_TOL_RAD:
            raise self.cannot_trim(f"heading off by {math.degrees(psi_err):+.1f} deg")
        if abs(vs_err_fps) > TRIM_VS_TOL_FPS:
            raise self.cannot_trim(f"vertical speed off by {vs_err_fps * 60.0:+.0f} ft/min")
        if not all(TRIM_THROTTLE_MIN < t < TRIM_THROTTLE_MAX for t in thr):
            raise self.cannot_trim(f"throttle saturated at {max(thr):.2f}")
        for i in range(self.n_engines):
            thrust = self.fdm[f"propulsion/engine[{i}]/thrust-lbs"]
            if not thrust > 0.0:
                raise self.cannot_trim(f"engine {i} gives no thrust")

    def tas_limits_kt(self) -> tuple[float, float]:
        """True-airspeed range [kt] that keeps CAS and Mach in the envelope right now."""
        vt = self._get("velocities/vtrue-kts")
        vc = max(self._get("velocities/vc-kts"), 1.0)
        mach = max(self._get("velocities/mach"), 1e-3)
        env = self.envelope
        lo = env.cas_min_mps / KT * vt / vc
        hi = min(env.cas_max_mps / KT * vt / vc, env.mach_max * vt / mach)
        return lo, max(lo, hi)

    def set_wind(self, wind_ned_fps: F64) -> None:
        """The atmosphere wind (north, east, down, ft/s: the air's velocity) from now on."""
        for prop, value in zip(P_WIND_NED, wind_ned_fps, strict=True):
            self._set(prop, value)

    def step(
        self,
        bank_rad: float,
        vs_mps: float,
        tas_mps: float,
        n_steps: int,
        wind_ned_fps: F64 | None = None,
    ) -> F64:
        """Write the setpoints (and the wind, if given), run ``n_steps`` model steps,
        return the raw state."""
        if not self.autopilot:
            raise DynamicsError("setpoints need the autopilot: this aircraft has none")
        if wind_ned_fps is not None:
            self.set_wind(wind_ned_fps)
        lo, hi = self.tas_limits_kt()
        self._bank.set_double_value(float(bank_rad))
        env = self.envelope
        self._vs.set_double_value(min(max(float(vs_mps), env.vs_min_mps), env.vs_max_mps) / FPS)
        self._tas.set_double_value(min(max(float(tas_mps) / KT, lo), hi))
        run = self.fdm.run
        for _ in range(n_steps):
            run()
        return self.raw()

    def raw(self) -> F64:
        return np.array([n.get_double_value() for n in self._raw_nodes], dtype=np.float64)


def raw_to_state(raw: F64, frame: LocalFrame) -> FleetState:
    """(N, len(RAW_PROPS)) JSBSim values -> FleetState in the simulation frame, SI."""
    col = RAW_INDEX
    lat = raw[:, col["position/lat-geod-rad"]]
    lon = raw[:, col["position/long-gc-rad"]]
    alt = raw[:, col["position/geod-alt-ft"]] * FT
    pos = frame.to_enu(lat, lon, alt)
    v_ecef = raw[:, [col[f"velocities/ecef-{a}-fps"] for a in "xyz"]] * FPS
    vel = frame.ecef_vel_to_enu(v_ecef)
    vel[:, 2] = raw[:, col["velocities/h-dot-fps"]] * FPS
    extra = {
        "lat_rad": lat.copy(),
        "lon_rad": lon.copy(),
        "pitch_rad": raw[:, col["attitude/theta-rad"]].copy(),
        "heading_rad": np.mod(raw[:, col["attitude/psi-rad"]], 2.0 * np.pi),
        "load_factor": raw[:, col["forces/load-factor"]].copy(),
        "cas_mps": raw[:, col["velocities/vc-kts"]] * KT,
        "tas_mps": raw[:, col["velocities/vtrue-kts"]] * KT,
        "mach": raw[:, col["velocities/mach"]].copy(),
        "throttle": raw[:, col["fcs/throttle-pos-norm[0]"]].copy(),
        "sideslip_rad": raw[:, col["aero/beta-rad"]].copy(),
    }
    return FleetState(
        pos_m=pos, vel_mps=vel, bank_rad=raw[:, col["attitude/phi-rad"]].copy(), extra=extra
    )


def wind_ned_fps(frame: LocalFrame, wind_en_mps: F64, lat_rad: F64, lon_rad: F64) -> F64:
    """(N, 3) wind north, east, down [ft/s] in each aircraft's local frame from the wind
    east, north [m/s] (N, 2) in the simulation frame: the same horizontal speed, its
    direction turned by the meridian convergence (as :func:`true_heading_at` turns a
    heading), no vertical component."""
    n = wind_en_mps.shape[0]
    v_frame = np.zeros((n, 3))
    v_frame[:, :2] = wind_en_mps
    v_ecef = v_frame @ frame.rot
    out = np.zeros((n, 3))
    for i in range(n):
        local = enu_rotation(float(lat_rad[i]), float(lon_rad[i])) @ v_ecef[i]
        horiz = math.hypot(local[0], local[1])
        speed = math.hypot(wind_en_mps[i, 0], wind_en_mps[i, 1])
        scale = speed / horiz if horiz > 0.0 else 0.0
        out[i, 0] = local[1] * scale / FPS
        out[i, 1] = local[0] * scale / FPS
    return out


def true_heading_at(frame: LocalFrame, heading_rad: float, lat_rad: float, lon_rad: float) -> float:
    """True heading at (lat, lon) of a direction given as a heading in the simulation frame.

    The frame's north is the reference point's; away from it the two differ by the meridian
    convergence (0.66 deg at 40 NM east of a reference at 45 deg N)."""
    d_frame = np.array([math.sin(heading_rad), math.cos(heading_rad), 0.0])
    d_local = enu_rotation(lat_rad, lon_rad) @ (d_frame @ frame.rot)
    return float(math.atan2(d_local[0], d_local[1]) % (2.0 * math.pi))


def starts_from(initial: list[InitialState], frame: LocalFrame) -> list[AircraftStart]:
    """Scenario start states (simulation frame, heading in that frame) -> geodetic starts."""
    if not initial:
        return []
    enu = np.array([s.pos_m for s in initial], dtype=np.float64)
    lat, lon, alt = frame.to_geodetic(enu)
    return [
        AircraftStart(
            aircraft_id=s.aircraft_id,
            type_name=s.type_name,
            lat_rad=float(lat[i]),
            lon_rad=float(lon[i]),
            alt_m=float(alt[i]),
            heading_rad=true_heading_at(frame, s.heading_rad, float(lat[i]), float(lon[i])),
            tas_mps=float(s.tas_mps),
            vs_mps=float(s.vs_mps),
        )
        for i, s in enumerate(initial)
    ]


def steps_per_cycle(cycle_s: float, rate_hz: float) -> int:
    n = round(cycle_s * rate_hz)
    if n < 1 or abs(n - cycle_s * rate_hz) > 1e-6 * max(1.0, n):
        raise DynamicsError(
            f"cycle of {cycle_s} s is not a whole number of {rate_hz:g} Hz model steps"
        )
    return int(n)


class LocalFleet:
    """A slice of the fleet flown in this process (what one worker owns)."""

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz = rate_hz
        self.folder = ModelFolder()
        self.aircraft: list[JSBSimAircraft] = []

    def reset(self, starts: list[AircraftStart], envelopes: list[Envelope]) -> F64:
        self.aircraft = []
        self.aircraft = [
            JSBSimAircraft(s, e, self.folder, self.rate_hz)
            for s, e in zip(starts, envelopes, strict=True)
        ]
        return self._stack([ac.reset() for ac in self.aircraft])

    def step(
        self,
        bank_rad: F64,
        vs_mps: F64,
        tas_mps: F64,
        n_steps: int,
        wind_ned_fps: F64 | None = None,
    ) -> F64:
        """Step every aircraft; ``wind_ned_fps`` (N, 3): the wind to fly in (None: as is)."""
        return self._stack(
            [
                ac.step(
                    float(bank_rad[i]),
                    float(vs_mps[i]),
                    float(tas_mps[i]),
                    n_steps,
                    None if wind_ned_fps is None else wind_ned_fps[i],
                )
                for i, ac in enumerate(self.aircraft)
            ]
        )

    @staticmethod
    def _stack(rows: list[F64]) -> F64:
        if not rows:
            return np.zeros((0, len(RAW_PROPS)), dtype=np.float64)
        return np.vstack(rows)

    def close(self) -> None:
        self.aircraft = []
        self.folder.remove()


class JSBSimDynamics:
    """The Dynamics protocol on JSBSim airliners; ``workers`` > 1 spreads them over processes.

    ``workers`` is the number of processes flying aircraft: with ``workers=N`` this process
    flies one share of the fleet and N - 1 spawned worker processes fly the others, the
    shares balanced by each type's step cost (:mod:`~acas_fdm.dynamics.jsbsim_workers`).

    Results are identical for any number of workers: every aircraft is its own FGFDMExec,
    stepped through the whole cycle with the same setpoints, and the raw JSBSim values are
    converted to the simulation frame in the main process.
    """

    def __init__(self, frame: LocalFrame, *, workers: int = 1, rate_hz: float = MODEL_RATE_HZ):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if rate_hz <= 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        self.frame = frame
        self.workers = workers
        self.rate_hz = float(rate_hz)
        self._local: LocalFleet | None = None
        self._pool: Any = None
        self._n = 0
        self._ready = False
        self.wind: Wind | None = None
        self._last_raw: F64 | None = None  # the last raw state (where the wind is taken)
        if workers > 1:
            # Started now, so the workers' interpreter start-up overlaps the caller's own.
            from acas_fdm.dynamics.jsbsim_workers import WorkerPool

            self._pool = WorkerPool(workers, self.rate_hz)

    def reset(self, initial: list[InitialState], envelopes: list[Envelope]) -> FleetState:
        if len(initial) != len(envelopes):
            raise DynamicsError(f"{len(initial)} initial states but {len(envelopes)} envelopes")
        starts = starts_from(initial, self.frame)
        if self.wind is not None and starts:
            lat = np.array([s.lat_rad for s in starts])
            lon = np.array([s.lon_rad for s in starts])
            alt = np.array([s.pos_m[2] for s in initial], dtype=float)
            w = wind_ned_fps(self.frame, self.wind.velocity_mps(alt), lat, lon)
            starts = [
                dataclasses.replace(s, wind_ned_fps=(float(w[i, 0]), float(w[i, 1]), 0.0))
                for i, s in enumerate(starts)
            ]
        self._ready = False
        self._n = len(starts)
        if self.workers == 1:
            if self._local is None:
                self._local = LocalFleet(self.rate_hz)
            raw = self._local.reset(starts, envelopes)
        else:
            from acas_fdm.dynamics.jsbsim_workers import WorkerPool

            if self._pool is None:
                self._pool = WorkerPool(self.workers, self.rate_hz)
            raw = self._pool.reset(starts, envelopes)
        self._ready = True
        return self._state(raw)

    def set_wind(self, wind: Wind | None) -> None:
        """Fly in ``wind`` from the next :meth:`reset` on (None: JSBSim's still air, no wind
        written, no wind keys in the state)."""
        self.wind = wind

    def _state(self, raw: F64) -> FleetState:
        state = raw_to_state(raw, self.frame)
        self._last_raw = raw
        if self.wind is not None:
            w = self.wind.velocity_mps(state.pos_m[:, 2])
            state.extra[WIND_EAST] = w[:, 0].copy()
            state.extra[WIND_NORTH] = w[:, 1].copy()
        return state

    def _wind_now(self) -> F64 | None:
        """(N, 3) local wind [ft/s] at each aircraft's last position (None: no wind)."""
        if self.wind is None or self._last_raw is None:
            return None
        raw, col = self._last_raw, RAW_INDEX
        lat = raw[:, col["position/lat-geod-rad"]]
        lon = raw[:, col["position/long-gc-rad"]]
        alt = raw[:, col["position/geod-alt-ft"]] * FT
        return wind_ned_fps(self.frame, self.wind.velocity_mps(alt), lat, lon)

    def step(self, setpoints: Setpoints, cycle_s: float) -> FleetState:
        if not self._ready:
            raise DynamicsError("step() before a successful reset()")
        n_steps = steps_per_cycle(cycle_s, self.rate_hz)
        bank = np.asarray(setpoints.bank_rad, dtype=np.float64)
        vs = np.asarray(setpoints.vs_mps, dtype=np.float64)
        tas = np.asarray(setpoints.tas_mps, dtype=np.float64)
        if not bank.shape == vs.shape == tas.shape == (self._n,):
            raise DynamicsError(f"setpoints must be ({self._n},) arrays, got {bank.shape}")
        wind = self._wind_now()
        if self._pool is not None:
            raw = self._pool.step(bank, vs, tas, n_steps, wind)
        elif self._local is not None:
            raw = self._local.step(bank, vs, tas, n_steps, wind)
        else:
            raise DynamicsError("step() after close()")
        return self._state(raw)

    @property
    def worker_pids(self) -> list[int]:
        """Process ids of the ``workers`` processes flying the aircraft: this process (it
        flies one share) and the spawned ones; empty with ``workers=1``."""
        return [] if self._pool is None else list(self._pool.pids)

    @property
    def spawned_pids(self) -> list[int]:
        """Process ids of the spawned worker processes (``workers - 1`` of them)."""
        return [] if self._pool is None else list(self._pool.spawned_pids)

    def close(self) -> None:
        self._ready = False
        if self._local is not None:
            self._local.close()
            self._local = None
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def __enter__(self) -> JSBSimDynamics:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
