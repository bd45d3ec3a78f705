"""Replays: replay.acmi (Tacview) and tracks.kml (Google Earth) read back agree with the
run's trajectory.csv; LoS / NMAC marked; ``acas-fdm replay`` rebuilds the same files."""

from __future__ import annotations

import csv
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from acas_fdm.cli import main
from acas_fdm.io.replay import read_acmi
from acas_fdm.units import FT

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
NS = {"k": "http://www.opengis.net/kml/2.2", "gx": "http://www.google.com/kml/ext/2.2"}


def _trajectory(run_dir: Path) -> dict[str, dict[str, np.ndarray]]:
    with (run_dir / "trajectory.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    out: dict[str, dict[str, np.ndarray]] = {}
    for ac in dict.fromkeys(r["aircraft"] for r in rows):
        mine = [r for r in rows if r["aircraft"] == ac]
        out[ac] = {
            k: np.array([float(r[k]) for r in mine])
            for k in ("time_s", "lat_deg", "lon_deg", "alt_ft", "heading_deg", "bank_deg")
        }
    return out


@pytest.fixture(scope="module")
def headon_none(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The head-on without avoidance (a LoS and an NMAC), with both replays."""
    out = tmp_path_factory.mktemp("headon")
    rc = main(["fly", str(SCENARIOS / "headon.toml"), "--model", "pointmass", "--resolver",
               "none", "--out", str(out), "--quiet", "--acmi", "--kml"])  # fmt: skip
    assert rc == 0
    return out


def test_acmi_reads_back_as_the_trajectory(headon_none: Path) -> None:
    acmi = read_acmi(headon_none / "replay.acmi")
    assert acmi.header == {"FileType": "text/acmi/tacview", "FileVersion": "2.2"}
    assert acmi.globals["ReferenceTime"] == "2000-01-01T00:00:00Z"
    assert {"ReferenceLongitude", "ReferenceLatitude"} <= set(acmi.globals)
    traj = _trajectory(headon_none)
    by_call = {props["CallSign"]: oid for oid, props in acmi.objects.items()}
    assert set(by_call) == set(traj) == {"AC1", "AC2"}
    for ac, cols in traj.items():
        props = acmi.objects[by_call[ac]]
        assert props["Type"] == "Air+FixedWing" and props["Name"] == "A320"
        s = np.array(acmi.samples[by_call[ac]])
        np.testing.assert_allclose(s[:, 0], cols["time_s"])
        np.testing.assert_allclose(s[:, 1], cols["lon_deg"], rtol=0, atol=1e-7)
        np.testing.assert_allclose(s[:, 2], cols["lat_deg"], rtol=0, atol=1e-7)
        np.testing.assert_allclose(s[:, 3], cols["alt_ft"] * FT, rtol=0, atol=0.01)
        np.testing.assert_allclose(s[:, 4], cols["bank_deg"], rtol=0, atol=0.01)
        np.testing.assert_allclose(s[:, 6], cols["heading_deg"], rtol=0, atol=0.01)
    with (headon_none / "events.csv").open(newline="") as f:
        los = [r for r in csv.DictReader(f) if r["kind"] in ("los", "nmac")]
    assert {r["kind"] for r in los} == {"los", "nmac"}
    for r in los:
        label = f"{'LoS' if r['kind'] == 'los' else 'NMAC'} AC1-AC2"
        at_start = [v for t, v in acmi.events if t == float(r["start_s"])]
        assert f"Bookmark|{label}" in at_start
        assert any(v.startswith(f"Message|1|2|{label}:") for v in at_start), at_start


def test_kml_reads_back_as_the_trajectory(headon_none: Path) -> None:
    root = ET.parse(headon_none / "tracks.kml").getroot()
    traj = _trajectory(headon_none)
    tracks = {
        pm.findtext("k:name", namespaces=NS): pm
        for pm in root.iterfind(".//k:Placemark", NS)
        if pm.find("gx:Track", NS) is not None
    }
    assert set(tracks) == set(traj)
    for ac, cols in traj.items():
        track = tracks[ac].find("gx:Track", NS)
        assert track is not None
        assert track.findtext("k:altitudeMode", namespaces=NS) == "absolute"
        whens = [e.text for e in track.iterfind("k:when", NS)]
        coords = np.array([[float(v) for v in (e.text or "").split()]
                           for e in track.iterfind("gx:coord", NS)])  # fmt: skip
        assert len(whens) == len(coords) == len(cols["time_s"])
        assert whens[0] == "2000-01-01T00:00:00Z" and whens[60] == "2000-01-01T00:01:00Z"
        np.testing.assert_allclose(coords[:, 0], cols["lon_deg"], rtol=0, atol=1e-7)
        np.testing.assert_allclose(coords[:, 1], cols["lat_deg"], rtol=0, atol=1e-7)
        np.testing.assert_allclose(coords[:, 2], cols["alt_ft"] * FT, rtol=0, atol=0.01)
    marks = [
        pm
        for pm in root.iterfind(".//k:Placemark", NS)
        if (pm.findtext("k:name", namespaces=NS) or "").startswith(("LoS", "NMAC"))
    ]
    assert len(marks) == 4  # LoS and NMAC, each aircraft
    los_ac1 = next(
        pm for pm in marks if pm.findtext("k:name", namespaces=NS) == "LoS AC1-AC2 (AC1)"
    )
    assert los_ac1.findtext("k:TimeStamp/k:when", namespaces=NS) is not None
    lon, lat, alt = (
        float(v) for v in (los_ac1.findtext(".//k:coordinates", namespaces=NS) or "").split(",")
    )
    with (headon_none / "events.csv").open(newline="") as f:
        start = next(float(r["start_s"]) for r in csv.DictReader(f) if r["kind"] == "los")
    ac1 = traj["AC1"]
    assert lon == pytest.approx(np.interp(start, ac1["time_s"], ac1["lon_deg"]), abs=1e-7)
    assert lat == pytest.approx(np.interp(start, ac1["time_s"], ac1["lat_deg"]), abs=1e-7)
    assert alt == pytest.approx(np.interp(start, ac1["time_s"], ac1["alt_ft"]) * FT, abs=0.01)


def test_replay_subcommand_rebuilds_the_same_files(headon_none: Path, tmp_path: Path) -> None:
    assert main(["replay", str(headon_none), "--out", str(tmp_path)]) == 0
    for name in ("replay.acmi", "tracks.kml"):
        assert (tmp_path / name).read_bytes() == (headon_none / name).read_bytes(), name


def test_replay_of_a_folder_without_trajectory_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["replay", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trajectory.csv" in err


def test_acmi_reader_partial_transforms(tmp_path: Path) -> None:
    path = tmp_path / "x.acmi"
    path.write_text(
        "FileType=text/acmi/tacview\nFileVersion=2.2\n0,ReferenceLongitude=2\n"
        "0,ReferenceLatitude=45\n#0\na1,T=0.5|0.25|1000|1|2|90,Name=A\\,B\n#1.5\na1,T=0.6||1010\n"
        "0,Event=Bookmark|here\n"
    )
    acmi = read_acmi(path)
    assert acmi.objects["a1"]["Name"] == "A,B"
    assert acmi.samples["a1"] == [(0.0, 2.5, 45.25, 1000.0, 1.0, 2.0, 90.0),
                                  (1.5, 2.6, 45.25, 1010.0, 1.0, 2.0, 90.0)]  # fmt: skip
    assert acmi.events == [(1.5, "Bookmark|here")]


def test_replay_of_a_killed_run_skips_torn_lines(headon_none: Path, tmp_path: Path) -> None:
    """A run killed mid-write may leave half a line in trajectory.csv and events.csv."""
    run = tmp_path / "run"
    shutil.copytree(headon_none, run)
    with (run / "trajectory.csv").open("a") as f:
        f.write("721.0,AC1,1.0")
    with (run / "events.csv").open("a") as f:
        f.write("700.0,701.0,AC1-AC2,AC1,AC2,los")
    assert main(["replay", str(run), "--acmi"]) == 0
    acmi = read_acmi(run / "replay.acmi")
    assert [len(s) for s in acmi.samples.values()] == [721, 721]
    assert sum(v.startswith("Bookmark|LoS") for _, v in acmi.events) == 1
