"""Replays of a run folder: Tacview's text ACMI 2.2 (``replay.acmi``) and Google Earth's KML
with time-stamped tracks (``tracks.kml``), both built from the folder's ``trajectory.csv``,
``events.csv`` and ``summary.csv`` (aircraft types), so that any run folder replays, whether
just flown (``acas-fdm fly --acmi --kml``) or later (``acas-fdm replay RUN_DIR``).

Positions are the trajectory's ``lat_deg``, ``lon_deg`` (WGS84) and ``alt_ft`` (the
simulation's geodetic altitude, written in metres as the formats want: both call it height
above mean sea level; the geoid's few tens of metres are left out, the same for every
aircraft). Attitude: ``bank_deg`` as roll (positive right wing down), ``pitch_deg`` where the
model has it (JSBSim), else the flight-path angle from the vertical and ground speeds (point
masses fly at zero angle of attack), ``heading_deg`` as yaw (true, clockwise from north).
Simulated time 0 is :data:`REFERENCE_TIME` (the runs have no date).

Losses of separation and NMACs are marked: in ACMI as a bookmark and a message naming both
aircraft at the event's start (and a message at its end), in KML as a time-stamped
placemark at each aircraft's position at the event's start.

:func:`read_acmi` is a small reader of what :func:`write_acmi` writes (and of the common
subset of ACMI text: frames, object properties, partial transforms, removals, events), used
by the tests to read the file back.
"""

from __future__ import annotations

import csv
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from acas_fdm.errors import InputError
from acas_fdm.units import FPM, FT, KT

F64 = NDArray[np.float64]

ACMI_FILE = "replay.acmi"
KML_FILE = "tracks.kml"
REFERENCE_TIME = "2000-01-01T00:00:00Z"  # simulated time 0
MARKED_KINDS = ("los", "nmac")  # events.csv kinds marked in the replays
KIND_LABEL = {"los": "LoS", "nmac": "NMAC"}
KML_NS = "http://www.opengis.net/kml/2.2"
GX_NS = "http://www.google.com/kml/ext/2.2"
# Track colours (KML aabbggrr), one per aircraft in turn.
KML_COLOURS = ("ff0000ff", "ffff0000", "ff00c000", "ff00ffff", "ffff00ff", "ffffff00")


@dataclass(slots=True, kw_only=True)
class Track:
    """One aircraft's samples, in time order (degrees, metres, seconds)."""

    aircraft_id: str
    type_name: str
    time_s: F64
    lat_deg: F64
    lon_deg: F64
    alt_m: F64
    roll_deg: F64
    pitch_deg: F64
    yaw_deg: F64

    def position_at(self, t_s: float) -> tuple[float, float, float]:
        """(lat, lon, alt) interpolated linearly at ``t_s`` (clamped to the track)."""
        return (
            float(np.interp(t_s, self.time_s, self.lat_deg)),
            float(np.interp(t_s, self.time_s, self.lon_deg)),
            float(np.interp(t_s, self.time_s, self.alt_m)),
        )


@dataclass(slots=True, kw_only=True)
class Marker:
    """A loss of separation or an NMAC between two aircraft (events.csv)."""

    kind: str
    start_s: float
    end_s: float
    aircraft_1: str
    aircraft_2: str
    min_h_nm: float
    min_v_ft: float

    @property
    def label(self) -> str:
        return f"{KIND_LABEL.get(self.kind, self.kind)} {self.aircraft_1}-{self.aircraft_2}"

    @property
    def detail(self) -> str:
        return f"min {self.min_h_nm:.2f} NM horizontally / {self.min_v_ft:.0f} ft vertically"


@dataclass(slots=True, kw_only=True)
class Run:
    name: str
    tracks: list[Track]
    markers: list[Marker] = field(default_factory=list)


def read_run(run_dir: Path) -> Run:
    """The tracks and markers of a run folder (``trajectory.csv``, ``events.csv``; types
    from ``summary.csv`` when there, the aircraft id otherwise)."""
    traj = run_dir / "trajectory.csv"
    if not traj.is_file():
        raise InputError(traj, None, "no such file (expected a run folder, as fly writes)")
    columns: dict[str, list[str]] = {}
    with traj.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, [])
        need = {"time_s", "aircraft", "lat_deg", "lon_deg", "alt_ft", "heading_deg", "bank_deg"}
        missing = sorted(need - set(header))
        if missing:
            raise InputError(traj, None, f"missing columns: {', '.join(missing)}")
        cols: dict[str, list[str]] = {name: [] for name in header}
        names = list(cols)
        for row in reader:
            if len(row) != len(names):
                continue  # a torn last line of a killed run
            for name, value in zip(names, row, strict=True):
                cols[name].append(value)
        columns = cols
    types = _types(run_dir / "summary.csv")
    ids = columns["aircraft"]
    order = list(dict.fromkeys(ids))
    arr = {
        name: np.array(columns[name], dtype=float)
        for name in (
            "time_s",
            "lat_deg",
            "lon_deg",
            "alt_ft",
            "heading_deg",
            "bank_deg",
            "pitch_deg",
            "vertical_speed_fpm",
            "ground_speed_kt",
        )
        if name in columns
    }
    who = np.array(ids)
    tracks = []
    for ac in order:
        sel = who == ac
        if "pitch_deg" in arr:
            pitch = arr["pitch_deg"][sel]
        elif "vertical_speed_fpm" in arr and "ground_speed_kt" in arr:
            pitch = np.degrees(
                np.arctan2(arr["vertical_speed_fpm"][sel] * FPM, arr["ground_speed_kt"][sel] * KT)
            )
        else:
            pitch = np.zeros(int(sel.sum()))
        tracks.append(
            Track(
                aircraft_id=ac,
                type_name=types.get(ac, ac),
                time_s=arr["time_s"][sel],
                lat_deg=arr["lat_deg"][sel],
                lon_deg=arr["lon_deg"][sel],
                alt_m=arr["alt_ft"][sel] * FT,
                roll_deg=arr["bank_deg"][sel],
                pitch_deg=pitch,
                yaw_deg=arr["heading_deg"][sel],
            )
        )
    return Run(name=_run_name(run_dir), tracks=tracks, markers=_markers(run_dir / "events.csv"))


def _run_name(run_dir: Path) -> str:
    """The scenario's name (run.csv), else the folder's."""
    path = run_dir / "run.csv"
    if path.is_file():
        with path.open(newline="") as f:
            info = {r[0]: r[1] for r in csv.reader(f) if len(r) == 2}
        if info.get("scenario"):
            return info["scenario"]
    return run_dir.name


def _types(path: Path) -> dict[str, str]:
    if not path.is_file():
        return {}
    with path.open(newline="") as f:
        return {r["aircraft"]: r["type"] for r in csv.DictReader(f) if r.get("type")}


def _markers(path: Path) -> list[Marker]:
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        rows = [
            r
            for r in csv.DictReader(f)
            if r.get("kind") in MARKED_KINDS and None not in r.values()  # not a torn line
        ]
    markers = [
        Marker(
            kind=r["kind"],
            start_s=float(r["start_s"]),
            end_s=float(r["end_s"]),
            aircraft_1=r["aircraft_1"],
            aircraft_2=r["aircraft_2"],
            min_h_nm=float(r["min_h_nm"]),
            min_v_ft=float(r["min_v_ft"]),
        )
        for r in rows
    ]
    return sorted(markers, key=lambda m: (m.start_s, m.kind, m.aircraft_1, m.aircraft_2))


def _reference(run: Run) -> tuple[int, int]:
    """Whole degrees (lon, lat) near the middle of the tracks: ACMI's reference point."""
    lon = np.concatenate([t.lon_deg for t in run.tracks]) if run.tracks else np.zeros(1)
    lat = np.concatenate([t.lat_deg for t in run.tracks]) if run.tracks else np.zeros(1)
    return round(float(np.median(lon))), round(float(np.median(lat)))


def _num(v: float, digits: int) -> str:
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _acmi_text(text: str) -> str:
    """A property value: commas escaped, no line breaks."""
    return " ".join(text.split()).replace(",", "\\,")


def write_acmi(run: Run, path: Path) -> Path:
    """Tacview text ACMI 2.2: a frame per sample time, an object per aircraft."""
    ref_lon, ref_lat = _reference(run)
    oid = {t.aircraft_id: f"{k + 1:x}" for k, t in enumerate(run.tracks)}
    lines = [
        "FileType=text/acmi/tacview",
        "FileVersion=2.2",
        f"0,ReferenceTime={REFERENCE_TIME}",
        f"0,ReferenceLongitude={ref_lon}",
        f"0,ReferenceLatitude={ref_lat}",
        "0,DataSource=acas-fdm",
        "0,DataRecorder=acas-fdm",
        f"0,Title={_acmi_text(run.name)}",
    ]
    # Lines by frame time; markers at their start and end.
    frames: dict[float, list[str]] = {}
    for tr in run.tracks:
        for i, t in enumerate(tr.time_s.tolist()):
            parts = [
                _num(tr.lon_deg[i] - ref_lon, 7),
                _num(tr.lat_deg[i] - ref_lat, 7),
                _num(tr.alt_m[i], 2),
                _num(tr.roll_deg[i], 2),
                _num(tr.pitch_deg[i], 2),
                _num(tr.yaw_deg[i], 2),
            ]
            line = f"{oid[tr.aircraft_id]},T={'|'.join(parts)}"
            if i == 0:
                line += (
                    f",Type=Air+FixedWing,Name={_acmi_text(tr.type_name)}"
                    f",CallSign={_acmi_text(tr.aircraft_id)}"
                )
            frames.setdefault(t, []).append(line)
    events: dict[float, list[str]] = {}
    for m in run.markers:
        ids = "|".join(oid[a] for a in (m.aircraft_1, m.aircraft_2) if a in oid)
        events.setdefault(m.start_s, []).extend(
            [
                f"0,Event=Bookmark|{_acmi_text(m.label)}",
                f"0,Event=Message|{ids}|{_acmi_text(f'{m.label}: {m.detail}')}",
            ]
        )
        events.setdefault(m.end_s, []).append(
            f"0,Event=Message|{ids}|{_acmi_text(f'{m.label} ends')}"
        )
    for t in sorted(set(frames) | set(events)):
        lines.append(f"#{_num(t, 3)}")
        lines.extend(frames.get(t, []))
        lines.extend(events.get(t, []))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@dataclass(slots=True, kw_only=True)
class Acmi:
    """What :func:`read_acmi` reads: global and object properties (last values), each
    object's transforms as (t, lon, lat, alt, roll, pitch, yaw) rows (reference added,
    missing components carried over), and the events as (t, value)."""

    header: dict[str, str]
    globals: dict[str, str]
    objects: dict[str, dict[str, str]]
    samples: dict[str, list[tuple[float, ...]]]
    events: list[tuple[float, str]]


def _split_props(line: str) -> list[str]:
    """Comma-separated properties, ``\\,`` an escaped comma."""
    out, cur, i = [], [], 0
    while i < len(line):
        c = line[i]
        if c == "\\" and i + 1 < len(line):
            cur.append(line[i + 1])
            i += 2
            continue
        if c == ",":
            out.append("".join(cur))
            cur = []
        else:
            cur.append(c)
        i += 1
    out.append("".join(cur))
    return out


def read_acmi(path: Path) -> Acmi:
    """Read a text ACMI file (see the module's note on what it covers)."""
    lines = path.read_text(encoding="utf-8-sig").splitlines()
    header: dict[str, str] = {}
    for line in lines[:2]:
        key, _, value = line.partition("=")
        header[key] = value
    if header.get("FileType") != "text/acmi/tacview":
        raise ValueError(f"{path}: not a text ACMI file")
    glob: dict[str, str] = {}
    objects: dict[str, dict[str, str]] = {}
    samples: dict[str, list[tuple[float, ...]]] = {}
    last_t: dict[str, list[float]] = {}
    events: list[tuple[float, str]] = []
    t = 0.0
    for line in lines[2:]:
        if not line or line.startswith("//"):
            continue
        if line.startswith("#"):
            t = float(line[1:])
            continue
        if line.startswith("-"):
            objects.pop(line[1:], None)
            continue
        oid, *props = _split_props(line)
        for prop in props:
            key, _, value = prop.partition("=")
            if oid == "0":
                if key == "Event":
                    events.append((t, value))
                else:
                    glob[key] = value
                continue
            if key == "T":
                prev = last_t.setdefault(oid, [0.0] * 6)
                comps = value.split("|")
                if len(comps) == 3:  # lon|lat|alt: attitude unchanged
                    comps = [*comps, "", "", ""]
                for k, c in enumerate(comps[:6]):
                    if c != "":
                        prev[k] = float(c)
                ref_lon = float(glob.get("ReferenceLongitude", 0.0))
                ref_lat = float(glob.get("ReferenceLatitude", 0.0))
                samples.setdefault(oid, []).append(
                    (t, prev[0] + ref_lon, prev[1] + ref_lat, *prev[2:6])
                )
            else:
                objects.setdefault(oid, {})[key] = value
    return Acmi(header=header, globals=glob, objects=objects, samples=samples, events=events)


def _when(t_s: float) -> str:
    base = datetime.fromisoformat(REFERENCE_TIME.replace("Z", "+00:00"))
    stamp = (base + timedelta(seconds=t_s)).astimezone(UTC)
    ms = stamp.microsecond // 1000
    return stamp.strftime("%Y-%m-%dT%H:%M:%S") + (f".{ms:03d}" if ms else "") + "Z"


def write_kml(run: Run, path: Path) -> Path:
    """KML 2.2 with Google's gx:Track: one time-stamped track per aircraft (altitude
    absolute), and a placemark at each aircraft's position at the start of each LoS / NMAC."""
    ET.register_namespace("", KML_NS)
    ET.register_namespace("gx", GX_NS)
    k_, g_ = f"{{{KML_NS}}}", f"{{{GX_NS}}}"
    kml = ET.Element(f"{k_}kml")
    doc = ET.SubElement(kml, f"{k_}Document")
    ET.SubElement(doc, f"{k_}name").text = run.name
    for k, _ in enumerate(run.tracks):
        style = ET.SubElement(doc, f"{k_}Style", id=f"track{k}")
        line = ET.SubElement(style, f"{k_}LineStyle")
        ET.SubElement(line, f"{k_}color").text = KML_COLOURS[k % len(KML_COLOURS)]
        ET.SubElement(line, f"{k_}width").text = "2"
    style = ET.SubElement(doc, f"{k_}Style", id="event")
    icon_style = ET.SubElement(style, f"{k_}IconStyle")
    ET.SubElement(icon_style, f"{k_}color").text = "ff0000ff"
    icon = ET.SubElement(icon_style, f"{k_}Icon")
    ET.SubElement(icon, f"{k_}href").text = "http://maps.google.com/mapfiles/kml/shapes/caution.png"
    folder = ET.SubElement(doc, f"{k_}Folder")
    ET.SubElement(folder, f"{k_}name").text = "tracks"
    for k, tr in enumerate(run.tracks):
        pm = ET.SubElement(folder, f"{k_}Placemark")
        ET.SubElement(pm, f"{k_}name").text = tr.aircraft_id
        ET.SubElement(pm, f"{k_}description").text = tr.type_name
        ET.SubElement(pm, f"{k_}styleUrl").text = f"#track{k}"
        track = ET.SubElement(pm, f"{g_}Track")
        ET.SubElement(track, f"{k_}altitudeMode").text = "absolute"
        for t in tr.time_s.tolist():
            ET.SubElement(track, f"{k_}when").text = _when(t)
        for i in range(len(tr.time_s)):
            ET.SubElement(
                track, f"{g_}coord"
            ).text = f"{_num(tr.lon_deg[i], 7)} {_num(tr.lat_deg[i], 7)} {_num(tr.alt_m[i], 2)}"
        for i in range(len(tr.time_s)):  # heading, tilt (pitch), roll
            ET.SubElement(
                track, f"{g_}angles"
            ).text = (
                f"{_num(tr.yaw_deg[i], 2)} {_num(tr.pitch_deg[i], 2)} {_num(tr.roll_deg[i], 2)}"
            )
    if run.markers:
        events = ET.SubElement(doc, f"{k_}Folder")
        ET.SubElement(events, f"{k_}name").text = "losses of separation"
        by_id = {t.aircraft_id: t for t in run.tracks}
        for m in run.markers:
            for ac in (m.aircraft_1, m.aircraft_2):
                who = by_id.get(ac)
                if who is None:
                    continue
                lat, lon, alt = who.position_at(m.start_s)
                pm = ET.SubElement(events, f"{k_}Placemark")
                ET.SubElement(pm, f"{k_}name").text = f"{m.label} ({ac})"
                ET.SubElement(
                    pm, f"{k_}description"
                ).text = f"{m.label} from {m.start_s:g} s to {m.end_s:g} s: {m.detail}"
                stamp = ET.SubElement(pm, f"{k_}TimeStamp")
                ET.SubElement(stamp, f"{k_}when").text = _when(m.start_s)
                ET.SubElement(pm, f"{k_}styleUrl").text = "#event"
                point = ET.SubElement(pm, f"{k_}Point")
                ET.SubElement(point, f"{k_}altitudeMode").text = "absolute"
                ET.SubElement(
                    point, f"{k_}coordinates"
                ).text = f"{_num(lon, 7)},{_num(lat, 7)},{_num(alt, 2)}"
    ET.indent(kml)
    ET.ElementTree(kml).write(path, encoding="UTF-8", xml_declaration=True)
    return path


def write_replays(
    run_dir: Path, *, acmi: bool, kml: bool, out_dir: Path | None = None
) -> list[Path]:
    """Write ``replay.acmi`` and / or ``tracks.kml`` of a run folder (into ``out_dir``,
    default the run folder); return the files written."""
    run = read_run(run_dir)
    dest = out_dir if out_dir is not None else run_dir
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    if acmi:
        written.append(write_acmi(run, dest / ACMI_FILE))
    if kml:
        written.append(write_kml(run, dest / KML_FILE))
    return written


__all__ = [
    "ACMI_FILE",
    "KML_FILE",
    "REFERENCE_TIME",
    "Acmi",
    "Marker",
    "Run",
    "Track",
    "read_acmi",
    "read_run",
    "write_acmi",
    "write_kml",
    "write_replays",
]
