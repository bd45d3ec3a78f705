"""The true airspeeds an aircraft type can fly at an altitude (ISA, no wind), SI."""

from __future__ import annotations

from collections.abc import Iterable

from acas_fdm.atmosphere import cas_to_tas, speed_of_sound
from acas_fdm.dynamics.base import Envelope

# Margin kept inside the CAS/Mach limits, so that a drawn speed also trims on JSBSim and
# leaves the guidance room to accelerate: 15 % of the speed range at each end (the slowest
# speeds of the envelope cannot hold a climb at altitude, measured by tools/trim_envelope.py).
SPEED_MARGIN = 0.15


def tas_range_mps(
    envelope: Envelope, alts_m: Iterable[float], margin: float = SPEED_MARGIN
) -> tuple[float, float]:
    """(lowest, highest) true airspeed inside ``envelope`` at every altitude of ``alts_m``,
    ``margin`` of the range kept free at both ends; lowest > highest when there is none."""
    lo, hi = 0.0, float("inf")
    for alt_m in alts_m:
        t_min = float(cas_to_tas(envelope.cas_min_mps, alt_m))
        t_max = min(
            float(cas_to_tas(envelope.cas_max_mps, alt_m)),
            envelope.mach_max * float(speed_of_sound(alt_m)),
        )
        pad = margin * (t_max - t_min)
        lo = max(lo, t_min + pad)
        hi = min(hi, t_max - pad)
    return lo, hi
