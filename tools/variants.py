"""Measure logic variants on every set at once (issue 9; docs/experiments.md, "Variants").

Each variant is a set of ``[logic]`` overrides. For each set the script writes a sweep file
in ``reports/variants/<set>/sweep.toml`` (the shipped base scenario, one configuration per
variant, the unequipped reference beside it where the set needs one), runs it with
``acas-fdm sweep`` (resumable: a finished run is not flown again) and prints one table row
per variant and set.

    python tools/variants.py --sets param,lincoln,poly16,poly32,poly100,fig11 \\
        --variants best,release,band,all          # see VARIANTS below
    python tools/variants.py --list               # the variants and their overrides

Sets (point mass):
- ``param``: scenarios/safety-encounters.toml's grid (2100 parametric encounters, six
  HMD x VMD strata, one intruder in five passive), sff and none;
- ``lincoln``: 2000 Lincoln-model encounters (scenarios/safety-lincoln.toml), sff and none;
- ``mixed``: the held-out set (scenarios/safety-mixed.toml, 2400 encounters, 1-2 intruders,
  half passive), sff and none; ``mixdev``: the same generator on seeds 20000-21199 (the
  held-out set's kind of encounter, other draws: for development);
- ``poly16``, ``poly32``, ``poly100``: the convergence polygons at R = 40 NM, seeds 0-9;
- ``fig11``: Figure 11's grid at R = 22-60 NM (n = 2, 4, 8, 16, seeds 0-9).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "variants"

# The polygon-era defaults (LogicParams) are "best"; every other variant overrides them.
RELEASE = {
    "release_miss_low": 1.0,
    "release_miss_high": 1.5,
    "release_isolated_only": True,
}  # r1-r5
BAND = {"vertical_band_ft": 1000.0}
MISS = {"passive_by_miss": True}
BLEND = {"normal_blend": 0.05}
# The defaults before issue 9 (the polygon's "best"): every option it added switched off.
V1 = {
    "release_miss_low": 0.0,
    "release_miss_high": 0.0,
    "release_isolated_only": False,
    "passive_by_miss": False,
    "normal_blend": 0.0,
    "vertical_split_passive": False,
    "vertical_band_ft": 0.0,
    "vertical_band_max_threats": 0,
    "att_course_error_max_deg": 180.0,
}
# The defaults before round 44 (the vertical gap judged on the plans switched on then).
R43 = {"release_vertical_gap": False, "release_gap_on_plan": False, "release_gap_hold_s": 0.0}
# The straight-line form of the vertical gap (round 43's): with it, the plan form off.
STRAIGHT = {"release_gap_on_plan": False, "release_gap_hold_s": 0.0}
VARIANTS: dict[str, dict[str, Any]] = {
    "best": {},  # the current defaults (LogicParams)
    "r43": R43,  # "best" before round 44 (every row before round 44 is over these)
    "v1": {**V1, **R43},
    # The release from 1.5 h0 to 2.0 h0 (best before it: 1.0 to 1.5 h0).
    "rel15": {"release_miss_low": 1.5, "release_miss_high": 2.0},
    "rel10": {"release_miss_low": 1.0, "release_miss_high": 1.5},
    "rel14": {"release_miss_low": 1.4, "release_miss_high": 1.9},
    "rel1416": {"release_miss_low": 1.4, "release_miss_high": 1.6},
    "release": RELEASE,
    "band": BAND,
    "miss": MISS,
    "blend": BLEND,
    "all": {**RELEASE, **BAND, **MISS, **BLEND},
    "release_all": {"release_miss_low": 1.0, "release_miss_high": 1.5},
    "bandenv": {"vertical_band_ft": 1000.0},
    # (round 2, removed option: the band widened by 1000 ft for every threat beyond one)
    "enc1": {**RELEASE, **MISS, **BLEND, "vertical_split_passive": True},
    "enc2": {**RELEASE, **MISS, **BLEND, "vertical_split_passive": True, **BAND},
    # The band for an aircraft with one threat only: in a crowd it has none.
    "enc5": {
        **RELEASE,
        **MISS,
        **BLEND,
        "vertical_split_passive": True,
        **BAND,
        "vertical_band_max_threats": 1,
    },
    # A crowd is other traffic the aircraft will conflict with (predicted miss < 1.6 h0),
    # not every pair within range (issue 9, round 13: the two-intruder encounters).
    "crowd": {"crowd_by_miss": True},
    "crowd2": {"crowd_by_miss": True, "vertical_band_max_threats": 2},
    # Intent (issue 10): the release predicts the miss with both aircraft levelling off at
    # their broadcast target altitudes (round 16).
    "intent": {"use_intent": True},
    # Symmetry under noise (issue 10, round 17): the horizontal sense and the repulsive
    # share both taken about the line of sight, which two noisy pictures see alike.
    "symlos": {"sign_by": "los_side", "flee_by": "los"},
    "fleelos": {"flee_by": "los"},
    # Against a passive intruder, the side by the miss of the own plan, not of the
    # manoeuvre (issue 9, round 18: a slow overtaking passive intruder flipped the sense
    # every few cycles).
    "planmiss": {"passive_miss_by_plan": True},
    # The split's sense against a passive intruder from where it will be at the closest
    # approach (round 18: passive climbers chased up to the band's edge), without and
    # with the broadcast target altitudes.
    "splitcpa": {"split_passive_by_cpa": True},
    "splitcpai": {"split_passive_by_cpa": True, "use_intent": True},
    # More of the flee share where the sliding direction runs along the pair's mean track
    # (an intruder abeam on a parallel track: the sliding force only brakes or speeds up).
    "adapt05": {"adaptive_blend_rad": 0.5},
    "padapt03": {"passive_adaptive_blend_rad": 0.3},
    "padapt05": {"passive_adaptive_blend_rad": 0.5},
    "padapt08": {"passive_adaptive_blend_rad": 0.8},
    # A 50 ft margin under the 1000 ft bar for the 6-DOF's overshoot of the band's edge.
    "band950": {"vertical_band_ft": 950.0},
    # The split never closes in on near traffic within a room (round 25).
    "room1200": {"split_room_ft": 1200.0},
    "room1500": {"split_room_ft": 1500.0},
    "room1200n2": {"split_room_ft": 1200.0, "split_room_max_near": 2},
    "room1200n4": {"split_room_ft": 1200.0, "split_room_max_near": 4},
    # The release's prediction extrapolates a climb or descent for at most this long
    # (issue 9, round 29: Lincoln nuisance, level-offs against traffic 13,000 ft away).
    "vhor60": {"release_vertical_horizon_s": 60.0},
    "vhor120": {"release_vertical_horizon_s": 120.0},
    "vhor180": {"release_vertical_horizon_s": 180.0},
    # The split's edge fade only for the pairs it moves away from (round 30: Figure 11 on
    # seeds 10-29), alone and with the intent (whose Lincoln nuisance is 0 %).
    "toward": {"split_toward_unfaded": True},
    "intenttoward": {"split_toward_unfaded": True, "use_intent": True},
    # A passive intruder's tie by the side the own aircraft is turning to (round 33:
    # chatter against slow overtaking passive intruders).
    "tieturn": {"passive_tie_by_turn_mps2": 0.1},
    "tieturn03": {"passive_tie_by_turn_mps2": 0.3},
    # Hold level only against a closing vertical rate (r37).
    "hold100": {"hold_level_closure_fpm": 100.0},
    "hold300": {"hold_level_closure_fpm": 300.0},
    "hold600": {"hold_level_closure_fpm": 600.0},
    # The attraction's course error clamped (r38: a waypoint behind turned towards).
    "turn90": {"att_course_error_max_deg": 90.0},  # the default since r38
    "turn180": {"att_course_error_max_deg": 180.0},  # the tracker before r38
    "turn60": {"att_course_error_max_deg": 60.0},
    "turn120": {"att_course_error_max_deg": 120.0},
    # The band only for an aircraft that sees one aircraft (r39); wider or none beyond.
    "vis1": {"vertical_band_max_visible": 1},
    "vis1b2000": {"vertical_band_max_visible": 1, "vertical_band_seen_ft": 2000.0},
    "vis1b3000": {"vertical_band_max_visible": 1, "vertical_band_seen_ft": 3000.0},
    "band1400": {"vertical_band_ft": 1400.0},
    "band1900": {"vertical_band_ft": 1900.0},
    "band3000": {"vertical_band_ft": 3000.0},
    # Round 41: a stronger repulsive share, and a band for crowds too, around the plan.
    "rb6": {"repulsive_blend_rad": 0.6},
    "rb6p14": {
        "repulsive_blend_rad": 0.6,
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "all",
    },
    "rb6h14": {
        "repulsive_blend_rad": 0.6,
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "hold",
    },
    "h14": {"vertical_band_crowd_ft": 1400.0, "vertical_band_on_plan": "hold"},
    # A crowd (more than one aircraft in sight, or more than one threat): a 1400 ft band
    # around the plan and a larger repulsive share.
    "vcb": {
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "crowd",
        "vertical_band_max_visible": 1,
        "vertical_band_seen_ft": 1400.0,
        "crowd_blend_rad": 0.3,
    },
    "vc": {
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "crowd",
        "vertical_band_max_visible": 1,
        "vertical_band_seen_ft": 1400.0,
    },
    "cb": {"crowd_blend_rad": 0.3},
    # Round 41's polygon exploration (flown per seed with ``acas-fdm fly``, the sets' own
    # scenarios and seeds; defined here so that each row can be flown again as a set).
    # Horizontal only (neither the hold nor the split), and what moves it at n = 32:
    **{
        name: {"hold_level_when_threatened": False, "vertical_split_rate_mps": 0.0, **extra}
        for name, extra in {
            "h": {},
            "h_rb0": {"repulsive_blend_rad": 0.0},
            "h_rb6": {"repulsive_blend_rad": 0.6},
            "h_rb10": {"repulsive_blend_rad": 1.0},
            "h_rb14": {"repulsive_blend_rad": 1.4},
            "h_miss": {"sign_by": "miss"},
            "h_vel": {"sign_by": "velocity"},
            "h_urg": {"saturation": "urgency"},
            "h_eta3": {"eta_tau_mps2": 3.0, "eta_s_mps2": 3.0, "eta_d_mps2": 3.0},
            "h_norel": {"release_miss_low": 100.0, "release_miss_high": 101.0},
            "h_ri": {"release_isolated_only": False},
            "h_rb6ri": {"repulsive_blend_rad": 0.6, "release_isolated_only": False},
            "h_rb10ri": {"repulsive_blend_rad": 1.0, "release_isolated_only": False},
        }.items()
    },
    # The whole logic with a larger repulsive share, and a 1400 ft band for every aircraft
    # (``vertical_band_max_threats = 0``) around the plan's span (b14) or the plan (p14).
    # Round 43: the same reaction volumes (k = 10, tau1 = 600 s) with a longer detection
    # range (the polygon's MVP reference sees the whole polygon, 200 NM): how much of the
    # polygon's vertical excursions is owed to seeing a head-on intruder only 171 s out.
    **{
        f"{pre}r{r}x": {
            **extra,
            "range_nm": float(r),
            "threshold_rule": "explicit",
            "ratio_k": 10.0,
        }
        for r in (60, 80, 120)
        for pre, extra in {
            "": {},
            "h_": {"hold_level_when_threatened": False, "vertical_split_rate_mps": 0.0},
        }.items()
    },
    **{
        f"x_{name}": {"hold_level_when_threatened": False, "vertical_split_rate_mps": 0.0, **extra}
        for name, extra in {
            "ad5": {"adaptive_blend_rad": 0.5},
            "ad10": {"adaptive_blend_rad": 1.0},
            "ad15": {"adaptive_blend_rad": 1.5},
            "rb6ad5": {"repulsive_blend_rad": 0.6, "adaptive_blend_rad": 0.5},
            "rb6ad10": {"repulsive_blend_rad": 0.6, "adaptive_blend_rad": 1.0},
            "rb10ad5": {"repulsive_blend_rad": 1.0, "adaptive_blend_rad": 0.5},
            "cb3": {"crowd_blend_rad": 0.3},
            "cb7": {"crowd_blend_rad": 0.7},
            "cb7ad5": {"crowd_blend_rad": 0.7, "adaptive_blend_rad": 0.5},
        }.items()
    },
    **{
        f"y_{name}": {
            "vertical_band_ft": 1400.0,
            "vertical_band_max_threats": 0,
            "vertical_band_on_plan": "all",
            **extra,
        }
        for name, extra in {
            "ad5": {"adaptive_blend_rad": 0.5},
            "ad10": {"adaptive_blend_rad": 1.0},
            "ad7": {"adaptive_blend_rad": 0.7},
            "rb6ad5": {"repulsive_blend_rad": 0.6, "adaptive_blend_rad": 0.5},
            "rb45ad5": {"repulsive_blend_rad": 0.45, "adaptive_blend_rad": 0.5},
            "ad10nh": {"adaptive_blend_rad": 1.0, "hold_level_when_threatened": False},
            "ad5nh": {"adaptive_blend_rad": 0.5, "hold_level_when_threatened": False},
            "cb7": {"crowd_blend_rad": 0.7},
            "cb3ad5": {"crowd_blend_rad": 0.3, "adaptive_blend_rad": 0.5},
        }.items()
    },
    **{
        f"z_{name}": {
            "vertical_band_max_threats": 0,
            "vertical_band_on_plan": "all",
            **extra,
        }
        for name, extra in {
            "b19ad7": {"vertical_band_ft": 1900.0, "adaptive_blend_rad": 0.7},
            "b19": {"vertical_band_ft": 1900.0},
            "b19ad7aa10": {
                "vertical_band_ft": 1900.0,
                "adaptive_blend_rad": 0.7,
                "att_accel_avoiding_mps2": 1.0,
            },
            "b14ad7aa10": {
                "vertical_band_ft": 1400.0,
                "adaptive_blend_rad": 0.7,
                "att_accel_avoiding_mps2": 1.0,
            },
            "b14ad7aa15": {
                "vertical_band_ft": 1400.0,
                "adaptive_blend_rad": 0.7,
                "att_accel_avoiding_mps2": 1.5,
            },
            "b14ad7nr": {
                "vertical_band_ft": 1400.0,
                "adaptive_blend_rad": 0.7,
                "release_isolated_only": False,
            },
        }.items()
    },
    **{
        f"w_{name}": extra
        for name, extra in {
            "ad3": {"adaptive_blend_rad": 0.3},
            "ad5": {"adaptive_blend_rad": 0.5},
            "ad7": {"adaptive_blend_rad": 0.7},
            "ad10": {"adaptive_blend_rad": 1.0},
            "cb3v2": {"crowd_blend_rad": 0.3, "crowd_blend_visible": 2},
            "cb6v2": {"crowd_blend_rad": 0.6, "crowd_blend_visible": 2},
        }.items()
    },
    **{
        f"u_{name}": {"adaptive_blend_rad": 0.5, **extra}
        for name, extra in {
            "ca": {"att_crowd_accel_max_mps2": 2.0, "att_crowd_accel_avoiding_mps2": 0.75},
            "ca10": {"att_crowd_accel_max_mps2": 2.0, "att_crowd_accel_avoiding_mps2": 1.0},
            "ca15": {"att_crowd_accel_max_mps2": 2.0, "att_crowd_accel_avoiding_mps2": 1.5},
            "aa10": {"att_accel_avoiding_mps2": 1.0},
            "aa15": {"att_accel_avoiding_mps2": 1.5},
            "ad4": {"adaptive_blend_rad": 0.4},
            "ad4aa10": {"adaptive_blend_rad": 0.4, "att_accel_avoiding_mps2": 1.0},
        }.items()
    },
    **{
        f"u_{name}": {"adaptive_blend_rad": 0.5, **extra}
        for name, extra in {
            "ca30": {"att_crowd_accel_max_mps2": 3.0, "att_crowd_accel_avoiding_mps2": 0.75},
            "ca30_10": {"att_crowd_accel_max_mps2": 3.0, "att_crowd_accel_avoiding_mps2": 1.0},
            "ad6ca": {
                "adaptive_blend_rad": 0.6,
                "att_crowd_accel_max_mps2": 2.0,
                "att_crowd_accel_avoiding_mps2": 0.75,
            },
            "cacb3": {
                "att_crowd_accel_max_mps2": 2.0,
                "att_crowd_accel_avoiding_mps2": 0.75,
                "crowd_blend_rad": 0.3,
            },
            "ca_85": {"att_crowd_accel_max_mps2": 2.0, "att_crowd_accel_avoiding_mps2": 0.85},
        }.items()
    },
    # Round 43: pairs kept apart vertically (adjacent flight levels) released, gaps held.
    "gap": {"release_vertical_gap": True},
    "gapcbca": {
        "release_vertical_gap": True,
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 2.0,
        "att_crowd_accel_avoiding_mps2": 0.75,
    },
    "gapri": {"release_vertical_gap": True, "release_isolated_only": False},
    "ri": {"release_isolated_only": False},
    **{
        name: {"release_vertical_gap": True, "release_gap_level_mps": 0.5, **extra}
        for name, extra in {
            "gapl": {},
            "gaplri": {"release_isolated_only": False},
            "gaplnh": {"release_gap_hold": False},
            "gaplrinh": {"release_isolated_only": False, "release_gap_hold": False},
        }.items()
    },
    "gapnh": {"release_vertical_gap": True, "release_gap_hold": False},
    # A crowd's own release, with a wider margin (``release_crowd_miss_low`` / ``_high``).
    **{
        f"{pre}rc{lo:g}".replace(".", ""): {
            **extra,
            "release_crowd_miss_low": lo,
            "release_crowd_miss_high": lo + 0.5,
        }
        for lo in (2.0, 2.5, 3.0, 4.0)
        for pre, extra in {
            "": {},
            "gapl": {"release_vertical_gap": True, "release_gap_level_mps": 0.5},
        }.items()
    },
    # Round 44: a crowd's pairs released when they miss on their plans too.
    "pl": {"release_crowd_on_plan": True},
    "plgapl": {
        "release_crowd_on_plan": True,
        "release_vertical_gap": True,
        "release_gap_level_mps": 0.5,
    },
    "plv": {"release_crowd_on_plan": True, "release_plan_vertical": True},
    "plvgapl": {
        "release_crowd_on_plan": True,
        "release_plan_vertical": True,
        "release_vertical_gap": True,
        "release_gap_level_mps": 0.5,
    },
    **{
        f"cmp{suffix}": {
            "crowd_by_plan_miss": True,
            "release_plan_vertical": True,
            **extra,
        }
        for suffix, extra in {
            "": {},
            "pl": {"release_crowd_on_plan": True},
            "gapl": {"release_vertical_gap": True, "release_gap_level_mps": 0.5},
            # (the first form: the split's crowd by the miss too, as ``cm``)
            "_cm": {"crowd_by_miss": True},
            # the plans' vertical speed the present one
            "nv": {"release_plan_vertical": False},
        }.items()
    },
    # Pairs whose plans' altitude bands are v0 apart released (``release_gap_on_plan``).
    **{
        f"gpp{suffix}": {"release_vertical_gap": True, "release_gap_on_plan": True, **extra}
        for suffix, extra in {
            "": {},
            "nh": {"release_gap_hold": False},
            "h60": {"release_gap_hold_s": 60.0},
            "h120": {"release_gap_hold_s": 120.0},
            "cmp": {"crowd_by_plan_miss": True, "release_plan_vertical": True},
        }.items()
    },
    # A crowd only of the threats an aircraft will conflict with (``crowd_by_miss``).
    "cm": {"crowd_by_miss": True},
    "gapcm": {"release_vertical_gap": True, "crowd_by_miss": True},
    "gaplcm": {"release_vertical_gap": True, "release_gap_level_mps": 0.5, "crowd_by_miss": True},
    "gaprinh": {
        "release_vertical_gap": True,
        "release_isolated_only": False,
        "release_gap_hold": False,
    },
    "gapricbca": {
        "release_vertical_gap": True,
        "release_isolated_only": False,
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 2.0,
        "att_crowd_accel_avoiding_mps2": 0.75,
    },
    "rb10": {"repulsive_blend_rad": 1.0},
    "rb10b14": {
        "repulsive_blend_rad": 1.0,
        "vertical_band_ft": 1400.0,
        "vertical_band_max_threats": 0,
    },
    "rb6b14": {
        "repulsive_blend_rad": 0.6,
        "vertical_band_ft": 1400.0,
        "vertical_band_max_threats": 0,
    },
    **{
        name: {
            "vertical_band_ft": band,
            "vertical_band_max_threats": 0,
            "vertical_band_on_plan": "all",
            **extra,
        }
        for name, band, extra in [
            ("p14", 1400.0, {}),
            ("p14rb45", 1400.0, {"repulsive_blend_rad": 0.45}),
            ("p14rb6", 1400.0, {"repulsive_blend_rad": 0.6}),
            ("p14rb10", 1400.0, {"repulsive_blend_rad": 1.0}),
            (
                "p14rb6nh",
                1400.0,
                {"repulsive_blend_rad": 0.6, "hold_level_when_threatened": False},
            ),
            ("p14rb6aa10", 1400.0, {"repulsive_blend_rad": 0.6, "att_accel_avoiding_mps2": 1.0}),
            ("p14rb6aa15", 1400.0, {"repulsive_blend_rad": 0.6, "att_accel_avoiding_mps2": 1.5}),
            ("p14rb8aa15", 1400.0, {"repulsive_blend_rad": 0.8, "att_accel_avoiding_mps2": 1.5}),
            ("p34", 3400.0, {}),
            ("p34rb6", 3400.0, {"repulsive_blend_rad": 0.6}),
        ]
    },
    # The 950 ft band of one threat kept, a 1400 ft band for a crowd (more than one threat)
    # around the plan in one of the ways ``vertical_band_on_plan`` offers.
    **{
        name: {
            "repulsive_blend_rad": 0.6,
            "vertical_band_crowd_ft": 1400.0,
            "vertical_band_on_plan": mode,
            **extra,
        }
        for name, mode, extra in [
            ("rb6crowd", "crowd", {}),
            ("rb6crowd_c300", "crowd", {"hold_level_closure_fpm": 300.0}),
            ("rb6crowd_nh", "crowd", {"hold_level_when_threatened": False}),
            ("rb6hold", "hold", {}),
            ("rb6hold_fl", "hold", {"hold_level_floor_m": 91.44}),
            (
                "rb6hold_flc",
                "hold",
                {"hold_level_floor_m": 91.44, "hold_level_closure_fpm": 300.0},
            ),
            ("rb6hold_nh", "hold", {"hold_level_when_threatened": False}),
        ]
    },
    "p14both_rb6nh": {
        "repulsive_blend_rad": 0.6,
        "vertical_band_ft": 1400.0,
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "all",
        "hold_level_when_threatened": False,
    },
    "vcb_miss": {
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "crowd",
        "vertical_band_max_visible": 1,
        "vertical_band_seen_ft": 1400.0,
        "crowd_blend_rad": 0.3,
        "hold_level_miss_h0": 1.0,
    },
    "unheld": {
        "vertical_band_ft": 1400.0,
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "unheld",
        "crowd_blend_rad": 0.3,
    },
    "unheld_miss": {
        "vertical_band_ft": 1400.0,
        "vertical_band_crowd_ft": 1400.0,
        "vertical_band_on_plan": "unheld",
        "crowd_blend_rad": 0.3,
        "hold_level_miss_h0": 1.0,
        "hold_level_floor_m": 91.44,
    },
    "cb15": {"crowd_blend_rad": 0.15},
    # A crowd's larger share with a stronger attraction (for every aircraft): the aircraft
    # pushed out of a crowd near their destination turn back to it on a tighter circle.
    "am20": {"att_accel_max_mps2": 2.0, "att_accel_avoiding_mps2": 1.0},
    "cbam20": {"crowd_blend_rad": 0.3, "att_accel_max_mps2": 2.0, "att_accel_avoiding_mps2": 1.0},
    "cbcam20": {
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 2.0,
        "att_crowd_accel_avoiding_mps2": 1.0,
    },
    "cbca": {
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 2.0,
        "att_crowd_accel_avoiding_mps2": 0.75,
    },
    "cbc175": {
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 1.75,
        "att_crowd_accel_avoiding_mps2": 0.875,
    },
    "cbc20_875": {
        "crowd_blend_rad": 0.3,
        "att_crowd_accel_max_mps2": 2.0,
        "att_crowd_accel_avoiding_mps2": 0.875,
    },
    "cbam25": {"crowd_blend_rad": 0.3, "att_accel_max_mps2": 2.5, "att_accel_avoiding_mps2": 1.25},
    "cb45": {"crowd_blend_rad": 0.45},
}

# Every variant but "best" was flown over the defaults before round 44 (``R43``): kept so,
# each option it names over them (the straight-line vertical gap where it names the gap;
# the plan form's rows with its hold whenever, as flown, unless they name another).
for _name, _over in VARIANTS.items():
    if _name == "best":
        continue
    if _name.startswith("gpp"):
        VARIANTS[_name] = {"release_gap_hold_s": 0.0, **_over}
    elif _over.get("release_vertical_gap"):
        VARIANTS[_name] = {**STRAIGHT, **_over}
    else:
        VARIANTS[_name] = {**R43, **_over}

# The along-track re-aim (round 45) switched off, as every variant before it was flown.
R44 = {"reaim_along": "none", "reaim_passive_only": False, "reaim_share": 1.0}
for _name in list(VARIANTS):
    if _name != "best":
        VARIANTS[_name] = {**R44, **VARIANTS[_name]}
VARIANTS["r44"] = R44  # "best" before round 45


def _reaim(
    mode: str, passive_only: bool = False, share: float = 1.0, miss_h0: float = 0.0
) -> dict[str, Any]:
    return {
        "reaim_along": mode,
        "reaim_passive_only": passive_only,
        "reaim_share": share,
        "reaim_miss_h0": miss_h0,
    }


# Round 45: over round 44's defaults (R44 plus what each names). The along-track force an
# aircraft cannot fly turned across its track (``reaim_along``): beyond its speed range's
# room ("env"), or beyond its thrust as well ("auth"); every pair's share or the passive
# intruders' only ("p"); the whole excess or a share of it (the digit: tenths).
VARIANTS.update(
    {
        "ra_env": _reaim("envelope"),
        "ra_auth": _reaim("authority"),
        "ra_env5": _reaim("envelope", share=0.5),
        "ra_env3": _reaim("envelope", share=0.3),
        "ra_auth3": _reaim("authority", share=0.3),
        "ra_envp": _reaim("envelope", True),
        "ra_envp5": _reaim("envelope", True, 0.5),
        "ra_envp7": _reaim("envelope", True, 0.7),
        # ... only for the pairs predicted to miss by under 1 h0 (1.5 h0) on straight lines.
        "ra_envp5m10": _reaim("envelope", True, 0.5, 1.0),  # the defaults since round 45
        "ra_envp5m15": _reaim("envelope", True, 0.5, 1.5),
        "ra_envpm10": _reaim("envelope", True, 1.0, 1.0),
        "ra_authp": _reaim("authority", True),
    }
)

SETS: dict[str, dict[str, Any]] = {
    "param": {
        "base": "safety-encounters.toml",
        "resolvers": ["sff", "none"],
    },
    "lincoln": {"base": "safety-lincoln.toml", "resolvers": ["sff", "none"]},
    "mixed": {"base": "safety-mixed.toml", "resolvers": ["sff", "none"]},
    # The held-out set's generator on other seeds: where its failure modes may be studied
    # (and options chosen) without touching the held-out draws.
    "mixdev": {
        "base": "safety-mixed.toml",
        "resolvers": ["sff", "none"],
        "seeds": "{ start = 20000, stop = 21199, step = 1 }",
    },
    # JSBSim: sff only; the unequipped reference is the shipped sweep's none runs (the
    # same draws; without avoidance the logic plays no part), in reports/<sweep>/runs.csv.
    "jsbsim": {
        "base": "safety-jsbsim.toml",
        "resolvers": ["sff"],
        "model": "jsbsim",
        # (or the ADS-B sweep's none runs: without avoidance the picture plays no part,
        # and its 200 draws are the same)
        "reference": ["reports/safety-jsbsim/runs.csv", "reports/surveillance-jsbsim/runs.csv"],
    },
    "lincoln-jsbsim": {
        "base": "safety-lincoln-jsbsim.toml",
        "resolvers": ["sff"],
        "model": "jsbsim",
        "reference": "reports/safety-lincoln-jsbsim/runs.csv",
    },
    "poly16": {"base": "convergence-16.toml", "seeds": 10, "resolvers": ["sff"]},
    "poly32": {"base": "convergence-32.toml", "seeds": 10, "resolvers": ["sff"]},
    "poly100": {"base": "convergence-100.toml", "seeds": 10, "resolvers": ["sff"]},
    # Random en-route traffic at the shipped density (one aircraft per 625 NM^2, level on
    # the semicircular rule, 20 % passive): 300 aircraft for 30 minutes, seeds 0-9.
    "traffic": {
        "base": "traffic-1000.toml",
        "seeds": 10,
        "resolvers": ["sff"],
        "vary": {'"generator.n"': "[300]", '"duration_s"': "[1800.0]"},
    },
    # The same draws unequipped (the logic plays no part: fly it with ``best`` only).
    "traffic-none": {
        "base": "traffic-1000.toml",
        "seeds": 10,
        "resolvers": ["none"],
        "vary": {'"generator.n"': "[300]", '"duration_s"': "[1800.0]"},
    },
    "fig11": {
        "base": "convergence-8.toml",
        "seeds": 10,
        "resolvers": ["sff"],
        "vary": {
            '"generator.n"': "[2, 4, 8, 16]",
            '"logic.range_nm"': "[" + ", ".join(str(r) for r in range(22, 61, 2)) + "]",
        },
    },
    # Figure 11's grid on other seeds (10-29): how robust "0 LoS at every R >= 22 NM" is.
    "fig11b": {
        "base": "convergence-8.toml",
        "seeds": "{ start = 10, stop = 29, step = 1 }",
        "resolvers": ["sff"],
        "vary": {
            '"generator.n"': "[2, 4, 8, 16]",
            '"logic.range_nm"': "[" + ", ".join(str(r) for r in range(22, 61, 2)) + "]",
        },
    },
}


ENCOUNTER_SETS = ("param", "lincoln", "mixed", "mixdev", "jsbsim", "lincoln-jsbsim")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(float(v)) if isinstance(v, float) else str(v)


def _sweep_text(set_name: str, variants: list[str], seeds_cap: int | None = None) -> str:
    spec = SETS[set_name]
    base = ROOT / "scenarios" / spec["base"]
    lines: list[str] = []
    if set_name in ENCOUNTER_SETS:
        # A shipped sweep file: its base scenario and grid, our configs and resolvers.
        import tomllib

        shipped = tomllib.loads(base.read_text())["sweep"]
        base_path = (base.parent / shipped["base"]).resolve()
        seeds = spec.get("seeds", shipped["seeds"])
        vary = shipped.get("vary", {})
        if isinstance(seeds, dict):
            seeds = "{ " + ", ".join(f"{k} = {v}" for k, v in seeds.items()) + " }"
        vary_lines = []
        for key, values in vary.items():
            items = []
            for v in values:
                if isinstance(v, dict):
                    pairs = ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items())
                    items.append("{ " + pairs + " }")
                else:
                    items.append(_toml_value(v))
            vary_lines.append(f'"{key}" = [{", ".join(items)}]')
    else:
        base_path = base.resolve()
        seeds = spec["seeds"]
        vary_lines = [f"{k} = {v}" for k, v in spec.get("vary", {}).items()]
    if seeds_cap is not None:
        seeds = min(int(seeds), seeds_cap) if isinstance(seeds, int) else seeds
    lines += [
        "[sweep]",
        f'name = "variants-{set_name}"',
        f'base = "{base_path}"',
        f"seeds = {seeds}",
        f'models = ["{spec.get("model", "pointmass")}"]',
        "resolvers = [" + ", ".join(f'"{r}"' for r in spec["resolvers"]) + "]",
        "plot = false",
    ]
    if vary_lines:
        lines += ["", "[sweep.vary]", *vary_lines]
    for name in variants:
        lines += ["", f"[sweep.configs.{name}]"]
        overrides = VARIANTS[name] or {"resolver": "sff"}
        for k, v in overrides.items():
            if k == "resolver":
                continue
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def run_set(
    set_name: str, variants: list[str], workers: int, tag: str, seeds_cap: int | None = None
) -> Path:
    out = OUT / (set_name + tag)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sweep.toml"
    path.write_text(_sweep_text(set_name, variants, seeds_cap))
    cmd = ["acas-fdm", "sweep", str(path), "--out", str(out), "--quiet"]
    cmd += ["--workers", str(workers)]
    subprocess.run(cmd, check=True, cwd=ROOT)
    return out


def _encounter_row(
    runs: pd.DataFrame, risk: pd.DataFrame | None, config: str, reference: pd.DataFrame | None
) -> dict[str, Any]:
    r = runs[runs["config"] == config]
    keys = [c for c in ("hmd_nm", "vmd_ft", "intruders", "seed") if c in r.columns]
    eq = r[r["resolver"] == "sff"].set_index(keys)
    ref_rows = r if reference is None else reference
    ref = ref_rows[ref_rows["resolver"] == "none"].set_index(keys)
    ref = ref.reindex(eq.index)
    # Pairs with a cooperative aircraft (a loss between two passive intruders is the same
    # either way; runs.csv written before the column: every pair).
    los_col = "los_equipped" if "los_equipped" in eq and "los_equipped" in ref else "los"
    nmac_col = "nmac_equipped" if "nmac_equipped" in eq else "nmac"
    los_eq, los_ref = eq[los_col] > 0, ref[los_col] > 0
    nmac_eq = eq[nmac_col] > 0
    rr = los_eq.sum() / max(los_ref.sum(), 1)
    nuis = np.nan
    if risk is not None:
        rk = risk[(risk["config"] == config) & (risk["resolver"] == "sff")]
        nc = rk["non_conflicts"].sum()
        nuis = (rk["nuisance_pct"].fillna(0.0) * rk["non_conflicts"]).sum() / nc if nc else np.nan
    return {
        "encounters": len(eq),
        "los_none": int(los_ref.sum()),
        "los": int(los_eq.sum()),
        "los_rr": round(float(rr), 4),
        "los_all": int((eq["los"] > 0).sum()),
        "los_all_none": int((ref["los"] > 0).sum()),
        "induced_los": int((los_eq & ~los_ref).sum()),
        "nmac": int(nmac_eq.sum()),
        "nuisance_pct": round(float(nuis), 1),
        "dev_max_pct": round(float(eq["max_deviation_pct"].max()), 2),
        "dev_over_5pct": int((eq["max_deviation_pct"] > 5.0).sum()),
        "alt_dev_max_ft": round(float(eq["max_alt_dev_ft"].max())),
        "alt_excess_max_ft": round(float(eq["max_alt_excess_ft"].max()))
        if "max_alt_excess_ft" in eq
        else np.nan,
        "alt_excess_over_1000ft": int((eq["max_alt_excess_ft"] > 1000.0).sum())
        if "max_alt_excess_ft" in eq
        else -1,
        "not_reached": int(eq["not_reached"].sum()),
    }


def _polygon_row(runs: pd.DataFrame, config: str, group: str | None) -> list[dict[str, Any]]:
    r = runs[runs["config"] == config]
    rows = []
    groups = [(None, r)] if group is None else list(r.groupby(group))
    for g, sub in groups:
        rows.append(
            {
                "group": "" if g is None else f"{group}={g}",
                "runs": len(sub),
                "runs_with_los": int((sub["los"] > 0).sum()),
                "los_pairs": int(sub["los"].sum()),
                # pairs with an equipped (cooperative) aircraft
                "los_equipped": int(sub["los_equipped"].sum()),
                "nmac": int(sub["nmac"].sum()),
                "mean_dev_pct": round(float(sub["mean_deviation_pct"].mean()), 2),
                "alt_dev_max_ft": round(float(sub["max_alt_dev_ft"].max())),
                "not_reached": int(sub["not_reached"].sum()),
                "min_sep_nm": round(float(sub["min_sep_nm"].min()), 2),
            }
        )
    return rows


def summarise(set_name: str, variants: list[str], tag: str) -> pd.DataFrame:
    out = OUT / (set_name + tag)
    runs = pd.read_csv(out / "runs.csv")
    failed = runs[runs["status"] != "ok"]
    rows = []
    for v in variants:
        if set_name in ENCOUNTER_SETS:
            risk = pd.read_csv(out / "risk.csv") if (out / "risk.csv").exists() else None
            refs = SETS[set_name].get("reference")
            refs = [refs] if isinstance(refs, str) else (refs or [])
            found = [ROOT / r for r in refs if (ROOT / r).exists()]
            reference = pd.read_csv(found[0]) if found else None
            row = {"set": set_name, "variant": v, **_encounter_row(runs, risk, v, reference)}
            rows.append(row)
        else:
            group = "n" if set_name in ("fig11", "fig11b") else None
            for row in _polygon_row(runs, v, group):
                rows.append({"set": set_name, "variant": v, **row})
    df = pd.DataFrame(rows)
    if len(failed):
        print(f"{set_name}: {len(failed)} failed runs", file=sys.stderr)
    return df


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--sets", default="param,lincoln,poly16,poly32,poly100,fig11")
    p.add_argument("--variants", default=",".join(VARIANTS))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--list", action="store_true")
    p.add_argument("--tag", default="", help="suffix of the output folders (a new round)")
    p.add_argument(
        "--seeds", type=int, default=None, help="at most this many seeds (a set with a count)"
    )
    p.add_argument("--no-run", action="store_true", help="only summarise what is there")
    args = p.parse_args(argv)
    if args.list:
        for k, v in VARIANTS.items():
            print(f"{k}: {v}")
        return 0
    variants = args.variants.split(",")
    for v in variants:
        if v not in VARIANTS:
            print(f"--variants: unknown variant {v!r}; known: {', '.join(VARIANTS)}")
            return 2
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    for s in args.sets.split(","):
        if s not in SETS:
            print(f"--sets: unknown set {s!r}; known: {', '.join(SETS)}")
            return 2
        if not args.no_run:
            run_set(s, variants, args.workers, args.tag, args.seeds)
        print(summarise(s, variants, args.tag).to_string(index=False), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
