"""Parameters of the symmetrical-force-field logic (SI units inside).

Every choice the paper leaves open is a named field here (see DESIGN.md, **choice**).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]


# A vertical distance within this of the vertical minimum counts as at the minimum, which
# keeps separation: flight levels converted from feet are multiples of the 1000 ft minimum
# only to the rounding (FL300 - FL290 = 304.7999999999993 m, FL310 - FL300 =
# 304.8000000000011 m). The separation monitor and the logic's vertical-gap release use it.
SEPARATION_TOLERANCE_M = 1e-6


class ThresholdRule(Enum):
    """How the reaction thresholds p1 = k p0 follow from the detection range R."""

    LOOKAHEAD = "lookahead"  # paper 3.4 literally: tau1 = R / (2 Vmax), k = tau1 / tau0
    RANGE = "range"  # h1 = R, k = R / h0 (reacts earlier)
    EXPLICIT = "explicit"  # k given as ``ratio_k``


class AlongReaim(Enum):
    """What becomes of the part of an aircraft's horizontal avoidance force along its own
    track that it cannot fly (``LogicParams.reaim_along``)."""

    NONE = "none"  # asked for as it is (the guidance clips it): the paper's isotropic point
    # The part beyond the speed envelope's room (near the type's slowest or fastest speed
    # at its altitude) is turned across the track.
    ENVELOPE = "envelope"
    # ... and the part beyond the longitudinal acceleration bound (thrust, 0.5-0.6 kt/s).
    AUTHORITY = "authority"


class SignBy(Enum):
    """What signs the horizontal sliding direction: relative velocity or acceleration."""

    VELOCITY = "velocity"
    ACCELERATION = "acceleration"
    # Every cooperative pair: each aircraft moves to the right of its line of sight to
    # the other, whatever the velocities (a one-way roundabout that never chatters).
    # Passive intruders are still signed by own velocity.
    LOS_RIGHT = "los_right"
    # Every pair: the side that increases the predicted miss distance (own aircraft moves
    # away from where the intruder will be at the closest point of approach); a tie (a
    # predicted collision, miss within ``tie_tolerance``) uses the tie-break. Odd in
    # (i, j), so cooperative pairs stay symmetrical.
    MISS = "miss"
    # Every cooperative pair: the one of the two tangent directions ``+-l`` that lies on
    # the right of the horizontal line of sight to the other (``l . (r x z) > 0``), not
    # ``+l`` whatever it is: ``l`` follows the potential's gradient, which for tau and s
    # turns with the relative velocity (its vertical part scaled by rho^2), so two noisy
    # pictures can put ``+l`` on opposite sides; the line of sight both see alike. With
    # the truth, still exactly antisymmetric. A tie (``l`` along the line of sight) keeps
    # ``+l``. Passive intruders as ``LOS_RIGHT``.
    LOS_SIDE = "los_side"


class FleeBy(Enum):
    """Which way the repulsive share of the horizontal force (``repulsive_blend_rad``) points."""

    GRADIENT = "gradient"  # away along the horizontal part of -grad U (the potential's)
    # Away from the intruder along the horizontal line of sight (-r): where the gradient
    # is nearly vertical (tau / s of pairs some thousand feet apart, whose vertical part is
    # scaled by rho^2) its horizontal direction is the pictures' rounding, the line of
    # sight both aircraft see alike. Odd in (i, j), as the gradient's.
    LOS = "los"


class TieBreak(Enum):
    """Tie-break when the signing vector has no component along l (both sides agree)."""

    LOS_RIGHT = "los_right"  # each aircraft moves to the right of its line of sight
    ADDRESS = "address"  # the lower 24-bit address takes +l


class LevelOff(Enum):
    """Shape of the level-off force (climbing/descending towards the intruder)."""

    TANGENT = "tangent"  # paper literal: negated projection of e_z on the tangent plane
    VERTICAL = "vertical"  # pure vertical force opposing the vertical motion


class Saturation(Enum):
    """Where the avoidance acceleration limit applies."""

    PAIR = "pair"  # each pair's |F| <= limit (keeps pair forces equal and opposite)
    SUM = "sum"  # the summed sliding force is scaled down to the limit
    # Sum the unsaturated potentials (the paper's 1/(p - p0) barrier, clipped at
    # ``raw_cap_factor`` times the limit), then scale the sum down to the limit: the
    # most urgent pair dominates instead of every saturated neighbour weighing the same.
    URGENCY = "urgency"


class BandOnPlan(Enum):
    """Which vertical bands follow the planned profile now (the others: the plan's span)."""

    NONE = "none"
    # only the crowd band (``vertical_band_crowd_m``) and the band of an aircraft that
    # sees more than ``vertical_band_max_visible`` (``vertical_band_seen_m``)
    CROWD = "crowd"
    ALL = "all"
    # Every band around the plan, but on the side of the route's start it never asks
    # for more than holding level (a hold stays legal; only moving further from the plan
    # than the edge is refused).
    HOLD = "hold"
    # Every band around the plan, except for an aircraft held level near a threat now
    # (``hold_level_when_threatened``): its band is the plan's span.
    UNHELD = "unheld"


class Attraction(Enum):
    """What the attractive force pulls towards."""

    WAYPOINT = "waypoint"  # straight at the next waypoint (a point attractor)
    LEG = "leg"  # along the planned leg, cutting back to it at a capped intercept angle


class Resolver(Enum):
    SFF = "sff"  # the paper: sliding, symmetrical forces
    REPULSIVE = "repulsive"  # classic potential field: F = -grad U (paper Figure 2 foil)
    NONE = "none"  # no avoidance: the attractive force alone
    # Baselines (issue 11), same interface: BlueSky's state-based detection with
    # Hoekstra's Modified Voltage Potential (logic/mvp.py), and velocity obstacles with
    # ORCA's reciprocal half-sharing on sampled candidates (logic/vo.py).
    MVP = "mvp"
    VO = "vo"


class MvpMode(Enum):
    """Which components of the MVP velocity change are flown (the rest: the plan)."""

    HORIZONTAL = "horizontal"  # BlueSky's usual setting
    VERTICAL = "vertical"
    BOTH = "both"


class MvpCommand(Enum):
    """How the MVP velocity change is turned into the acceleration command."""

    # dv / mvp_time_constant_s, capped at the avoidance acceleration limit (the attraction's
    # first-order tracker)
    TRACKER = "tracker"
    # BlueSky's: the new velocity v + dv asked for at once, bounded only by the guidance's
    # envelope (bank limit, speed rate and range), as BlueSky's autopilot flies the
    # resolution track and speed at its bank limit and acceleration
    DIRECT = "direct"


@dataclass(frozen=True, slots=True, kw_only=True)
class LogicParams:
    # Minima (protection volume), paper section 6.2 experiments.
    tau0_s: float = 60.0
    s0_s: float = 60.0
    h0_m: float = 4.0 * 1852.0
    v0_m: float = 1000.0 * 0.3048
    # Detection range R and the threshold rule.
    range_m: float = 40.0 * 1852.0
    threshold_rule: ThresholdRule = ThresholdRule.RANGE
    ratio_k: float = 3.0  # used with ThresholdRule.EXPLICIT
    vmax_mps: float = 8.0 * 1852.0 / 60.0  # the paper's 8 NM/min, for LOOKAHEAD
    # Scaling (eta) of each potential for a cooperative intruder, m/s^2: U is an
    # acceleration. U^p = eta_p * (p0/(p - p0) - p0/(p1 - p0)).
    eta_tau_mps2: float = 1.5
    eta_s_mps2: float = 1.5
    eta_d_mps2: float = 1.5
    passive_factor: float = 2.0  # eta(passive) = passive_factor * eta(cooperative)
    # SUM: a pair's forces stay equal and opposite; the aircraft's total is scaled to
    # its limit, so the most threatening pairs are not drowned by the many (measured).
    saturation: Saturation = Saturation.SUM
    # Diverging pairs (d increasing) exert no force: with a large reaction volume the
    # distance term would otherwise keep pushing aircraft that are already parting.
    ignore_diverging: bool = True
    # Tilt of the horizontal sliding force away from the intruder (0: the paper's pure
    # sliding force). A repulsive share keeps a many-aircraft roundabout from tightening
    # into a ring (the ring trap); the pair stays symmetrical (both terms are odd).
    repulsive_blend_rad: float = 0.3
    flee_by: FleeBy = FleeBy.GRADIENT
    # Extra tilt where the sliding line is along the pair's mean velocity (nearly parallel
    # converging aircraft: sliding would be a speed change an airliner cannot make);
    # scaled by |l . mean velocity direction|, a symmetric function of the pair.
    adaptive_blend_rad: float = 0.0
    # The same extra tilt against passive intruders only (added to ``adaptive_blend_rad``
    # there): an intruder abeam on a nearly parallel track, which the sliding force only
    # brakes or speeds up against, is fled from instead. No pair of cooperative aircraft
    # is touched (their forces stay what they are, exactly antisymmetric).
    passive_adaptive_blend_rad: float = 0.0
    # Extra repulsive share for the pairs of a crowd: where either aircraft of the pair
    # sees more than ``crowd_blend_visible`` aircraft within the detection range (both
    # judge alike from the same picture, so a cooperative pair's forces stay exactly
    # antisymmetric), the blend angle is ``repulsive_blend_rad + crowd_blend_rad``. A
    # two-aircraft encounter is never touched. 0: off.
    crowd_blend_rad: float = 0.0
    crowd_blend_visible: int = 1
    raw_cap_factor: float = 100.0  # Saturation.URGENCY only
    # An along-track force an airliner cannot fly: a sliding force along the own track
    # (an intruder crossing ahead, passed by speeding up or braking) asks for a speed
    # change, but the type's speed range at cruise altitudes is narrow and its thrust gives
    # a tenth of the acceleration a bank gives. With ``reaim_along`` the part of each
    # aircraft's summed horizontal force (after saturation) along its track beyond what it
    # can fly now (``Traffic.along_room_mps2``: forward and backward) is turned across the
    # track, to the side that opens the predicted misses of the pairs that asked for it:
    # pair j weighs by its force's along-track part, and its side is ``c . (-m_j) / |m_j|``
    # (c: right of the own track, m_j: where j will be at the closest point of approach),
    # to the right where the miss is under ``reaim_tie_h0`` h0 (rules of the air). Per
    # aircraft, on the sum, like the saturation: every pair force stays exactly
    # antisymmetric. The horizontal norm never grows. Round 45: on by default (half the
    # excess, against passive intruders predicted to miss by under h0 only:
    # docs/experiments.md, "Round 45").
    reaim_along: AlongReaim = AlongReaim.ENVELOPE
    reaim_tie_h0: float = 0.1
    reaim_share: float = 0.5  # the share of the excess turned across the track
    # Only the passive intruders' share of the excess (their forces' along-track parts
    # over all the pairs'), to their sides: a cooperative pair's other aircraft makes the
    # speed change it cannot (and a crowd of cooperative aircraft is not touched).
    reaim_passive_only: bool = True
    # Only the pairs whose straight-line predicted horizontal miss is under this many h0
    # (0: every pair): a pair that will miss anyway (an intruder overtaking abeam, say) asks
    # for no turn. Round 45's default: 1 h0.
    reaim_miss_h0: float = 1.0
    # Release of pairs that will not conflict: a pair's force is scaled by a fade from 1,
    # where its predicted miss distance (scaled distance at the closest point of approach
    # of the straight-line prediction, the pair's current distance if it is parting) is at
    # most ``release_miss_low`` h0, to 0 from ``release_miss_high`` h0 (symmetric in the
    # pair). ``release_miss_high <= release_miss_low``: off (the paper).
    release_miss_low: float = 1.4
    release_miss_high: float = 1.6
    # Release only pairs alone: neither aircraft has any other threat (a potential > 0,
    # closing); in a crowd every pair keeps its force.
    release_isolated_only: bool = True
    # ... and in a crowd, the same release with these thresholds instead (h0, scaled
    # distance; ``release_crowd_miss_high <= release_crowd_miss_low``: off, a crowd's
    # pairs keep their whole force). A wider margin where others push: traffic that will
    # pass 12 NM away among eight neighbours is no threat, a neighbour of a roundabout is.
    release_crowd_miss_low: float = 0.0
    release_crowd_miss_high: float = 0.0
    # ... and in a crowd, the release of a pair that will miss both as it flies now and
    # as both aircraft's plans ask (each cooperative aircraft broadcasts the velocity its
    # plan asks for now: the course to its next waypoint at its planned speed, its present
    # vertical speed; a passive one's plan is its present velocity). A convergence's
    # aircraft all fly towards one point on their plans, so its pairs keep their forces
    # until they have passed it; en-route neighbours that will pass clear on their routes
    # are released. Symmetric in the pair bit for bit (both judge from the same two
    # plans; the plans' prediction is on straight lines). False: off (the crowd keeps
    # every force).
    release_crowd_on_plan: bool = False
    # ... with the plan's vertical speed the planned profile's (the planned rate towards
    # the next waypoint's altitude, as the attraction asks it: an aircraft the split has
    # moved off its profile is predicted back on it) instead of the present one.
    release_plan_vertical: bool = False
    # The forces' release (not the split's) counts as a crowd only the threats the
    # aircraft will conflict with as it flies now or on the plans (``crowd_by_miss``'s
    # test, and ``release_crowd_on_plan``'s prediction): a convergence's aircraft, pushed
    # apart, still fly towards one point on their plans; en-route neighbours that pass
    # clear on their routes make no crowd. The split's crowds stay every threat (or
    # ``crowd_by_miss``'s, on the present velocities). False: off.
    crowd_by_plan_miss: bool = False
    # Release of pairs kept apart vertically: a pair whose straight-line prediction keeps
    # it at least v0 apart vertically (to ``SEPARATION_TOLERANCE_M``) all the time it is
    # within ``max(release_miss_high, 1) * h0`` horizontally cannot lose separation on
    # that prediction (two aircraft level at adjacent flight levels, 1000 ft apart, the
    # common case of en-route traffic): no force, whether in a crowd or not, and it is no
    # threat to anybody's crowd, band or split. Symmetric in (i, j) bit for bit (the
    # same window and the opposite gaps). A vertical manoeuvre of either that closes the
    # gap ends the release on the next cycle. False: off (the paper: 1000 ft apart is
    # the edge of the protection volume, and every crossing at adjacent levels is avoided).
    # On since round 44, in its plan form (``release_gap_on_plan``).
    release_vertical_gap: bool = True
    # ... only for pairs whose two aircraft fly level, within this vertical speed (0:
    # whatever their vertical speeds, on the prediction alone). A climb or descent
    # through a crowd (a convergence, a split) is not a prediction to release a pair on.
    release_gap_level_mps: float = 0.0
    # ... and nobody closes the gap to traffic at least v0 away that will come within
    # the window (``vertical_gap_hold``). False: the release alone.
    release_gap_hold: bool = True
    # ... judged on the plans instead of the straight lines: a pair whose altitude bands
    # are at least v0 apart, each aircraft's spanning its present altitude and its
    # broadcast target altitude (where its present climb or descent ends: ADS-B's
    # selected altitude, ``Traffic.intent_alt_m``), each level or moving towards its
    # target, however near they come horizontally (the straight-line form: only those
    # that come within the window). A convergence's aircraft, bound for one altitude, are
    # never such a pair; cruising traffic at different flight levels always is. Held
    # (``release_gap_hold``), within the window, against those and against any traffic
    # at least v0 away now whose target is at least v0 from the own target the same way
    # round (an aircraft that leaves its level to avoid a third one must not climb into
    # the level above). False: the straight-line prediction.
    release_gap_on_plan: bool = True
    # ... held only against the traffic that comes within the window within this time
    # (s; 0: whenever it does). A split away from a same-level threat may dip towards
    # traffic at the next level that passes far ahead, and is back before it comes.
    # 60 s since round 44.
    release_gap_hold_s: float = 60.0
    # ... where the band of an aircraft climbing or descending goes on this far beyond its
    # target (the capture's overshoot: the point mass's first-order tracker overshoots
    # a level by some 4 % of its last 160 m, a 6-DOF aircraft by more).
    release_gap_capture_m: float = 100.0 * 0.3048
    # What makes a crowd (for ``release_isolated_only`` and ``vertical_band_max_threats``):
    # False, any other threat (a potential > 0, closing); True, only another threat the
    # aircraft will conflict with, its predicted miss under ``release_miss_high`` h0 (the
    # far traffic every pair within range is a threat of does not make a crowd).
    crowd_by_miss: bool = False
    # Intent (issue 10): every aircraft broadcasts its target altitude, where its present
    # climb or descent ends (ADS-B target-state reports: ``Traffic.intent_alt_m``), and
    # the release predicts each pair's miss with both aircraft levelling off there (a
    # climb that will stop short of the other's level is not a conflict) instead of on
    # straight lines. Off: the straight-line prediction (the paper's).
    use_intent: bool = False
    # Without intent (or beyond it): the release's prediction extrapolates a climb or
    # descent for at most this long, level after (s; 0: for ever, the straight line). A
    # 2000 ft/min descent 13,000 ft above a climber is not a conflict three minutes out:
    # both level off long before (Lincoln encounters: most of the nuisance). Symmetric in
    # the pair (both aircraft's times are judged alike), so cooperative pairs stay exact.
    release_vertical_horizon_s: float = 0.0
    # Passive intruders signed by the predicted miss (as ``SignBy.MISS``) whatever
    # ``sign_by``: the own aircraft takes full responsibility and never manoeuvres so as
    # to reduce the predicted miss distance.
    passive_by_miss: bool = True
    # ... with the own aircraft's miss predicted on its plan (the velocity its attraction
    # asks for now: the course to the next waypoint at the planned speed, the present
    # vertical speed), not on its present velocity. The side then does not follow the
    # manoeuvre it commands: with the present velocity, a slow overtaking intruder's
    # predicted side flips as the own aircraft turns or brakes, and the sense with it,
    # every few cycles (bank reversals, no resolution).
    passive_miss_by_plan: bool = False
    # ... and where that side is a tie (``tie_tolerance``) against a passive intruder, the
    # side the own aircraft is already turning to (its horizontal acceleration along the
    # sliding line, when above this, m/s^2), not the rules of the air: a stateless
    # hysteresis. Without it, a slow overtaking passive intruder puts the predicted miss
    # on the tie's edge, and the sense flips between the miss's side and the rules' every
    # few seconds (mixdev seed 20715: 35 bank reversals). 0: off.
    passive_tie_by_turn_mps2: float = 0.0
    # Sliding direction strategy.
    sign_by: SignBy = SignBy.LOS_RIGHT
    tie_break: TieBreak = TieBreak.LOS_RIGHT
    tie_tolerance: float = 0.02  # |l . w_hat| below this is a tie
    vs_threshold_mps: float = 2.54  # 500 ft/min: "climbing or descending"
    # The scaled distance makes U steep vertically, so the tangent-plane projection of
    # e_z is almost horizontal (and points towards the intruder): VERTICAL levels off.
    level_off: LevelOff = LevelOff.VERTICAL
    # While an intruder threatens, the attractive force does not drive the aircraft
    # vertically towards it (no saw-tooth between level-off and the planned climb).
    hold_level_when_threatened: bool = True
    hold_level_band_m: float = 2000.0 * 0.3048  # only threats closer than this vertically
    # ... and not closer than this: holding within the vertical minimum of a threat would
    # keep the pair co-altitude; better to go on through its level.
    hold_level_floor_m: float = 0.0
    # ... and only when the climb or descent closes the vertical gap to the threat: the own
    # demanded (or present) vertical speed minus the threat's present one, towards it, above
    # this rate. Two aircraft of one stream descending alike do not hold each other level
    # (the polygon's chain of holds, each aircraft above a neighbour a few feet lower).
    # 0: off (the sign of the own vertical motion alone decides).
    hold_level_closure_mps: float = 0.0
    # ... and only when it matters at the closest point of approach: climbing or
    # descending as the attraction demands, the predicted miss (the scaled distance at
    # the CPA of the straight lines, within ``split_cpa_horizon_s``) would be below this
    # many h0, and held level it would be larger. Two aircraft that climb alike, or a
    # climb that passes the threat's level far from it, hold nobody level. 0: off.
    hold_level_miss_h0: float = 0.0
    # Vertical split (dense traffic, where a roundabout has no room left horizontally).
    # An aircraft with cooperative threats closer than ``vertical_split_band_m``
    # vertically moves away from them vertically at up to ``vertical_split_rate_mps``:
    # its attractive vertical demand (and the hold) becomes ``sense * rate``, ``sense`` the
    # mean of the pairs' senses (+1 above the threat, -1 below, an exact tie in altitude:
    # the lower 24-bit address down, so odd in (i, j)) weighted by their potentials: +-1
    # against threats on one side, about 0 (hold) between threats above and below.
    # A threat counts when it is within ``vertical_split_near_m`` horizontally, not parting
    # horizontally faster than ``vertical_split_diverging_mps`` and, everyone flying
    # level, its potential is at least ``vertical_split_level`` times the limit (judged
    # level so that the split's own vertical motion never changes the set it is computed
    # from: no chatter). A pair's sense fades linearly to 0 from ``vertical_split_fade_m``
    # of vertical separation to the band's edge (no bang at the edge, fewer conflicts).
    # 0: off (the paper).
    vertical_split_rate_mps: float = 2000.0 * 0.3048 / 60.0
    vertical_split_band_m: float = 2000.0 * 0.3048
    vertical_split_level: float = 0.3
    # 8 NM: the shipped head-on pair, parted horizontally by 8.6-8.7 NM, never splits.
    vertical_split_near_m: float = 8.0 * 1852.0
    # A pair that has passed (parting at about twice the speed) no longer counts.
    vertical_split_diverging_mps: float = 200.0 * 1852.0 / 3600.0
    vertical_split_fade_m: float = 1600.0 * 0.3048
    # Split from passive intruders too (the own aircraft alone moves away vertically;
    # no sense to share): full responsibility, where a level-off cannot help.
    vertical_split_passive: bool = True
    # ... and its sense against a passive intruder away from where the intruder will be
    # when the pair leaves close quarters (``vertical_split_near_m`` on the straight-line
    # horizontal prediction, at most ``split_cpa_horizon_s`` ahead; its present vertical
    # speed until then, levelling off at its broadcast target altitude with
    # ``use_intent``), not from where it is now: a passive climber from below that will
    # go on above is passed below, not chased up to the vertical band's edge. The own
    # aircraft is held where it is in that prediction (its split is what is chosen).
    split_passive_by_cpa: bool = False
    split_cpa_horizon_s: float = 600.0
    # The split never closes in on other traffic near it horizontally (within
    # ``vertical_split_near_m``) faster than the altitude gain times the vertical gap beyond
    # this room, nor at all within it: a crowd's mean sense (the threats below outweighing
    # a faded one above) must not drive an aircraft into a neighbour 1900 ft above that
    # is itself pushed down (Figure 11, n = 16, R = 22 NM, seed 14). 0: off.
    split_room_m: float = 0.0
    # The edge fade (``vertical_split_fade_m``) weighs only the pairs the split moves away
    # from: the mean sense is computed once with it, then again with the pairs on the side
    # it moves towards at their full sense (-+1): a neighbour 1900 ft above, which the fade
    # leaves almost no weight, holds an aircraft that its threats below push up.
    split_toward_unfaded: bool = False
    # ... only for an aircraft with at most this many aircraft near it (0: whatever their
    # number).
    split_room_max_near: int = 0
    # With the split on, the "climbing or descending" threshold for cooperative pairs
    # (at least ``vs_threshold_mps``): an aircraft splitting is not a climber to be
    # levelled off (measured: with 500 ft/min, level-off forces, which have no horizontal
    # part, take over the dense roundabout and n = 32 loses separation).
    split_vs_threshold_mps: float = 2100.0 * 0.3048 / 60.0
    # Vertical band: whatever the avoidance demands, the vertical speed command keeps the
    # aircraft within this distance of its planned altitude profile (the flight plan's
    # altitude at this time, as the FMS knows it), approached at the altitude gain: a
    # level change to a target (plan +- band), captured and held, then returned. 0: off.
    # 950 ft: 50 ft inside issue 9's 1000 ft bar, the margin a 6-DOF airliner needs (its
    # vertical-speed loop overshoots the edge it captures by up to 39 ft on the parametric
    # JSBSim set, none with 950; the point-mass sets lose nothing: docs/experiments.md, r21-r24).
    vertical_band_m: float = 950.0 * 0.3048
    # ... for an aircraft with at most this many threats (each counts its own: visible,
    # closing, potential > 0); 0: whatever their number. A crowd needs room vertically.
    vertical_band_max_threats: int = 1
    # ... and an aircraft with more threats gets this band instead (0: none).
    vertical_band_crowd_m: float = 0.0
    # ... and only for an aircraft that sees at most this many aircraft (within the
    # detection range, threats or not; 0: whatever their number); one that sees more gets
    # ``vertical_band_seen_m`` (0: no band). Round 39 (docs/experiments.md): without a band
    # for an aircraft that sees two, the three-aircraft encounters lose a third fewer
    # encounters but climb or descend up to 7000 ft beyond the plan (a passive descender
    # chased down); off.
    vertical_band_max_visible: int = 0
    vertical_band_seen_m: float = 0.0
    # Which bands have their edges around the planned profile now (plan +- band, moving
    # with the plan's vertical speed) instead of around the altitudes the plan spans from
    # the route's start: an aircraft held level while its plan climbs is brought along.
    vertical_band_on_plan: BandOnPlan = BandOnPlan.NONE
    # Attractive force (the paper's "autopilot"), never given by the paper.
    # A point attractor at a polygon's centre turns the roundabout into an orbit (the
    # ring trap); LEG follows the planned line and passes the centre abeam.
    attraction: Attraction = Attraction.WAYPOINT
    att_intercept_max_rad: float = 0.7853981633974483  # 45 deg, LEG only
    att_intercept_scale_m: float = 5.0 * 1852.0  # cross-track error for the full angle
    att_time_constant_s: float = 20.0  # horizontal velocity error -> acceleration
    att_alt_gain_per_s: float = 0.05  # altitude error -> vertical speed demand
    att_vs_time_constant_s: float = 10.0  # vertical speed error -> acceleration
    att_accel_max_mps2: float = 1.5  # cap on the attractive acceleration
    # The course the attraction steers by is at most this far from the present track
    # (a waypoint behind is turned towards as one abeam is: the velocity tracker otherwise
    # brakes more than it turns, and a direct-to back to a missed waypoint turns at a few
    # hundredths of a degree per second). pi: off (the paper's tracker). 90 degrees since
    # round 38 (docs/experiments.md): the encounter sets and Figure 11 the same, n = 100
    # a pair and five aircraft not arriving fewer.
    att_course_error_max_rad: float = np.pi / 2.0
    # Cap while the strongest threat is saturated (interpolated on U / limit): a weaker
    # pull back to the plan while avoiding keeps a roundabout from tightening.
    att_accel_avoiding_mps2: float = 0.75
    # A crowd's attraction (an aircraft that sees more than ``crowd_blend_visible``
    # aircraft within the detection range): these caps instead of the two above, so that
    # an aircraft pushed out of a crowd turns back to its route on a tighter circle. A
    # two-aircraft encounter is never touched. 0: off.
    att_crowd_accel_max_mps2: float = 0.0
    att_crowd_accel_avoiding_mps2: float = 0.0
    # The force's normal near a crossing of two potentials (where the dominating term
    # changes): a blend of the terms' normals over this relative gap (0: the dominating
    # term alone, the paper, whose normal jumps at the crossing).
    normal_blend: float = 0.05
    # Gradient guard: |q| = |r^T D w| floor relative to d * |w| (tau near CPA).
    grad_guard: float = 1e-3
    resolver: Resolver = Resolver.SFF
    # Baselines (``resolver = "mvp"`` / ``"vo"``): state-based detection (straight-line
    # prediction of both aircraft) of a loss of h0 / v0 within the look-ahead, resolved to
    # the protected zone enlarged by the margin factor (BlueSky: 300 s, 1.05).
    mvp_lookahead_s: float = 300.0
    mvp_margin: float = 1.05
    mvp_mode: MvpMode = MvpMode.HORIZONTAL
    # The share of its MVP displacement each aircraft of a cooperative pair flies: 1, each
    # the full displacement (BlueSky: the pair together resolves twice over); 0.5, exactly
    # half each (the two changes add up to the displacement). Passive intruders: 1.
    mvp_cooperative_share: float = 1.0
    # The horizontal velocity change is flown as ``dv / T`` with this time constant (the
    # vertical one with ``att_vs_time_constant_s``); VO flies its velocity the same way.
    mvp_time_constant_s: float = 5.0
    # How MVP flies its change (``MvpCommand``): ``tracker`` with the time constant above,
    # or ``direct``, BlueSky's new velocity at once within the aircraft's envelope.
    mvp_command: MvpCommand = MvpCommand.TRACKER
    # The resume rule's test "going back to the plan is clear" assumes a cooperative
    # intruder goes back too (the mirror change); False: it flies on as it is.
    mvp_resume_reciprocal: bool = True
    vo_lookahead_s: float = 300.0
    vo_margin: float = 1.05
    # Candidate velocities: headings evenly around the circle from the planned track, times
    # speeds from ``vo_speed_min_factor`` to ``vo_speed_max_factor`` of the planned speed.
    vo_headings: int = 72
    vo_speeds: int = 3
    vo_speed_min_factor: float = 0.85
    vo_speed_max_factor: float = 1.05

    def ratio(self) -> float:
        """k = p1 / p0, the same for every parameter (paper 3.4)."""
        return float(self.ratio_at(self.range_m))

    def ratio_at(self, range_m: float | F64) -> float | F64:
        """k at the detection range ``range_m`` instead of ``self.range_m``: a scalar, or
        an array of ranges (one per run of a batch) giving an array of ratios."""
        if self.threshold_rule is ThresholdRule.EXPLICIT:
            return self.ratio_k
        if self.threshold_rule is ThresholdRule.RANGE:
            return range_m / self.h0_m
        tau1 = range_m / (2.0 * self.vmax_mps)
        return tau1 / self.tau0_s

    @property
    def rho(self) -> float:
        """Scale of the vertical axis in the scaled distance: rho = h0 / v0."""
        return self.h0_m / self.v0_m

    @property
    def uses_plan_intent(self) -> bool:
        """Whether the release reads the broadcast plans (``Traffic.intent_vel_mps``)."""
        return self.release_crowd_on_plan or self.crowd_by_plan_miss
