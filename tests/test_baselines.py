"""Issue 11's baselines, ``mvp`` (logic/mvp.py) and ``vo`` (logic/vo.py): properties of the
commands (permutation invariance, a cooperative MVP pair's opposite changes, the exact
head-on that must not stall) and scenario regressions on point masses, each against the
``none`` baseline losing separation (so the test can fail)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acas_fdm.io import load_scenario
from acas_fdm.logic import mvp
from acas_fdm.logic.attractive import attractive_force
from acas_fdm.logic.params import LogicParams, MvpCommand, MvpMode, Resolver
from acas_fdm.logic.resolve import Plan, Traffic, commands
from acas_fdm.scenario import Model
from acas_fdm.simulation import RunResult, run

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
NM, FT = 1852.0, 0.3048
U_MAX = 0.3 * 9.80665


def _picture(seed: int, n: int) -> tuple[Traffic, Plan]:
    """A random but dense picture: n aircraft within 30 NM, FL300 +- 2000 ft, converging
    roughly on the origin, with a plan straight through it at their speed."""
    rng = np.random.default_rng(seed)
    pos = np.column_stack(
        [
            rng.uniform(-30, 30, n) * NM,
            rng.uniform(-30, 30, n) * NM,
            (30000 + rng.uniform(-2000, 2000, n)) * FT,
        ]
    )
    hdg = np.arctan2(-pos[:, 0], -pos[:, 1]) + rng.uniform(-0.5, 0.5, n)
    speed = rng.uniform(200, 250, n)
    vel = np.column_stack([speed * np.sin(hdg), speed * np.cos(hdg), rng.uniform(-10, 10, n)])
    traffic = Traffic(
        pos_m=pos,
        vel_mps=vel,
        acc_mps2=np.zeros((n, 3)),
        cooperative=rng.uniform(size=n) < 0.7,
        address=rng.permutation(np.arange(0x100000, 0x100000 + 10 * n, 10))[:n],
    )
    target = -pos.copy()
    target[:, 2] = pos[:, 2]
    plan = Plan(
        target_m=target,
        has_target=np.ones(n, dtype=bool),
        speed_mps=speed,
        planned_vs_mps=np.full(n, 5.0),
    )
    return traffic, plan


def _permuted(traffic: Traffic, plan: Plan, p: np.ndarray) -> tuple[Traffic, Plan]:
    return (
        Traffic(
            pos_m=traffic.pos_m[p],
            vel_mps=traffic.vel_mps[p],
            acc_mps2=traffic.acc_mps2[p],
            cooperative=traffic.cooperative[p],
            address=traffic.address[p],
        ),
        Plan(
            target_m=plan.target_m[p],
            has_target=plan.has_target[p],
            speed_mps=plan.speed_mps[p],
            planned_vs_mps=plan.planned_vs_mps[p],
        ),
    )


PARAMS = {
    "mvp": LogicParams(resolver=Resolver.MVP, range_m=100 * NM),
    "mvp-both": LogicParams(resolver=Resolver.MVP, range_m=100 * NM, mvp_mode=MvpMode.BOTH),
    "mvp-direct": LogicParams(
        resolver=Resolver.MVP, range_m=100 * NM, mvp_command=MvpCommand.DIRECT
    ),
    "vo": LogicParams(resolver=Resolver.VO, range_m=100 * NM, vo_headings=36),
}


@pytest.mark.parametrize("name", list(PARAMS))
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 7), data=st.data())
def test_commands_are_permutation_invariant(name: str, seed: int, n: int, data: st.DataObject):
    params = PARAMS[name]
    traffic, plan = _picture(seed, n)
    p = np.array(data.draw(st.permutations(list(range(n)))))
    u_max = np.full(n, U_MAX)
    a, avo = commands(traffic, plan, params, u_max)
    a_p, avo_p = commands(*_permuted(traffic, plan, p), params, u_max)
    np.testing.assert_allclose(a_p, a[p], atol=1e-9)
    np.testing.assert_allclose(avo_p.force, avo.force[p], atol=1e-9)
    np.testing.assert_array_equal(avo_p.mode, avo.mode[np.ix_(p, p)])


@settings(max_examples=50, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    mode=st.sampled_from(list(MvpMode)),
    share=st.sampled_from([0.5, 1.0]),
    command=st.sampled_from(list(MvpCommand)),
)
def test_cooperative_mvp_pair_changes_are_opposite(
    seed: int, mode: MvpMode, share: float, command: MvpCommand
):
    traffic, _ = _picture(seed, 2)
    traffic = replace(traffic, cooperative=np.ones(2, dtype=bool))
    params = LogicParams(mvp_mode=mode, mvp_cooperative_share=share, mvp_command=command)
    r = traffic.pos_m[None, :, :] - traffic.pos_m[:, None, :]
    w = traffic.vel_mps[None, :, :] - traffic.vel_mps[:, None, :]
    dv, tie = mvp.mvp_velocity_changes(r, w, traffic.cooperative, traffic.address, params)
    np.testing.assert_array_equal(dv[1, 0], -dv[0, 1])  # exactly, not just nearly
    assert tie[0, 1] == tie[1, 0]
    # The commands, with no attraction and the plan the current velocity: opposite too.
    res = mvp.resolve(
        r,
        w,
        traffic.vel_mps,
        traffic.vel_mps,
        np.zeros((2, 3)),
        traffic.cooperative,
        traffic.address,
        ~np.eye(2, dtype=bool),
        params,
        np.full(2, U_MAX),
    )
    np.testing.assert_array_equal(res.accel[1], -res.accel[0])


def test_exact_head_on_tie_turns_both_right() -> None:
    """Relative velocity on the line of sight: no CPA direction; each turns right."""
    params = LogicParams()
    pos = np.array([[0.0, 0.0, 9000.0], [0.0, 40 * NM, 9000.0]])
    vel = np.array([[0.0, 230.0, 0.0], [0.0, -230.0, 0.0]])  # north and south bound
    r = pos[None, :, :] - pos[:, None, :]
    w = vel[None, :, :] - vel[:, None, :]
    dv, tie = mvp.mvp_velocity_changes(
        r, w, np.ones(2, dtype=bool), np.array([1, 2], dtype=np.int64), params
    )
    assert tie[0, 1] and tie[1, 0]
    assert dv[0, 1, 0] > 0.0  # northbound: east is right
    assert dv[1, 0, 0] < 0.0  # southbound: west is right
    # A vertical tie (same altitude, level): the lower address goes down.
    assert dv[0, 1, 2] < 0.0 < dv[1, 0, 2]


def test_direct_command_asks_the_whole_change_at_once() -> None:
    """``direct``: ``dv / 1 s``, not capped at the avoidance limit (the guidance's bank
    limit binds); ``tracker``: ``dv / 5 s`` within it. The same pair, the same change."""
    pos = np.array([[0.0, 0.0, 9000.0], [2 * NM, 30 * NM, 9000.0]])
    vel = np.array([[0.0, 230.0, 0.0], [0.0, -230.0, 0.0]])
    r = pos[None, :, :] - pos[:, None, :]
    w = vel[None, :, :] - vel[:, None, :]
    coop, addr, vis = np.ones(2, dtype=bool), np.array([1, 2]), ~np.eye(2, dtype=bool)
    out = {}
    for command in MvpCommand:
        params = LogicParams(mvp_command=command)
        dv, _ = mvp.mvp_velocity_changes(r, w, coop, addr, params)
        res = mvp.resolve(
            r, w, vel, vel, np.zeros((2, 3)), coop, addr, vis, params, np.full(2, U_MAX)
        )
        out[command] = (dv[0, 1], res.accel[0])
    dv, a = out[MvpCommand.DIRECT]
    np.testing.assert_allclose(a[:2], dv[:2] / mvp.DIRECT_S)
    assert np.linalg.norm(a) > U_MAX
    dv, a = out[MvpCommand.TRACKER]
    assert np.linalg.norm(a) <= U_MAX * (1 + 1e-12)
    a_h = dv[:2] / 5.0  # horizontal mode: the vertical change is not flown
    np.testing.assert_allclose(a[:2], a_h * min(1.0, U_MAX / np.linalg.norm(a_h)))


def test_resume_rule_tests_the_plan_velocity_with_direct() -> None:
    """``logic/resolve.py``'s planned velocity ``v + a_att * time_constants``: with
    ``direct`` the plan's own velocity (the attraction's target); with ``tracker`` the
    tracker's constants, as before (a quarter of the way back with 5 s and 20 s)."""
    pos = np.array([[0.0, 0.0, 9000.0]])
    vel = np.array([[0.0, 200.0, 0.0]])
    target = np.array([[50 * NM, 0.0, 9000.0]])  # due east, at the same altitude
    speed = np.array([220.0])
    for command, fraction in ((MvpCommand.DIRECT, 1.0), (MvpCommand.TRACKER, 0.25)):
        params = LogicParams(resolver=Resolver.MVP, mvp_command=command)
        full = attractive_force(
            pos,
            vel,
            target,
            np.ones(1, dtype=bool),
            speed,
            np.full(1, 5.0),
            replace(params, att_accel_max_mps2=1e12),
        )
        v_des = vel + full * mvp.time_constants(params)
        plan = np.array([[220.0, 0.0, 0.0]])
        np.testing.assert_allclose(v_des, vel + fraction * (plan - vel), atol=1e-9)


def fly(name: str, resolver: Resolver, command: MvpCommand = MvpCommand.TRACKER) -> RunResult:
    s = load_scenario(SCENARIOS / f"{name}.toml")
    s = replace(s, logic=replace(s.logic, resolver=resolver, mvp_command=command))
    return run(s, model=Model.POINTMASS)


@pytest.mark.parametrize("name", ["headon", "crossing", "passive-intruder"])
def test_baselines_keep_separation_where_none_loses_it(name: str) -> None:
    assert fly(name, Resolver.NONE).los > 0, f"{name}: the baseline must lose separation"
    runs = [(Resolver.MVP, c) for c in MvpCommand] + [(Resolver.VO, MvpCommand.TRACKER)]
    for resolver, command in runs:
        r = fly(name, resolver, command)
        label = f"{name}, {resolver.value}, {command.value}"
        assert r.los == 0, f"{label}: {r.los} pairs lost separation"
        assert r.nmac == 0
        # The exact head-on does not stall: every aircraft reaches its destination.
        assert r.not_reached == 0, f"{label}: {r.not_reached} not reached"
        assert r.min_sep_nm >= 4.0


def test_selectable_everywhere(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``resolver = "mvp"`` and the baselines' [logic] keys in a scenario, ``--resolver vo``
    on the command line, ``resolvers = [...]`` in a sweep."""
    from acas_fdm.cli import main
    from acas_fdm.io.scenario_file import parse_scenario
    from acas_fdm.io.sweep_file import load_sweep
    from acas_fdm.tomlfile import read_toml

    doc = read_toml(SCENARIOS / "headon.toml")
    doc["resolver"] = "mvp"
    doc["logic"] = {
        "mvp_mode": "both",
        "mvp_lookahead_s": 240.0,
        "vo_headings": 36,
        "mvp_command": "direct",
    }
    s = parse_scenario(doc, source=SCENARIOS / "headon.toml", name_default="headon")
    assert s.logic.resolver is Resolver.MVP and s.logic.mvp_mode is MvpMode.BOTH
    assert s.logic.mvp_command is MvpCommand.DIRECT
    assert s.logic.mvp_lookahead_s == 240.0 and s.logic.vo_headings == 36
    rc = main(["fly", str(SCENARIOS / "headon.toml"), "--model", "pointmass", "--resolver",
               "vo", "--quiet", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 0
    spec = load_sweep(SCENARIOS / "baselines.toml")
    assert set(spec.resolvers) == {"mvp", "vo"}
    assert {t.resolver for t in spec.tasks()} == {"mvp", "vo"}
    assert len(spec.tasks()) == 2 * 2 * 3 * 10  # configs x resolvers x n x seeds


@pytest.mark.parametrize("name", list(PARAMS))
def test_a_batch_gives_each_run_its_own_commands(name: str) -> None:
    """Runs stacked in a batch (the sweep's vectorised state) get what they get alone."""
    params = PARAMS[name]
    runs = [_picture(seed, 5) for seed in (3, 4, 5)]
    u_max = np.full(5, U_MAX)
    alone = [commands(t, p, params, u_max)[0] for t, p in runs]
    stack = Traffic(
        pos_m=np.stack([t.pos_m for t, _ in runs]),
        vel_mps=np.stack([t.vel_mps for t, _ in runs]),
        acc_mps2=np.stack([t.acc_mps2 for t, _ in runs]),
        cooperative=np.stack([t.cooperative for t, _ in runs]),
        address=np.stack([t.address for t, _ in runs]),
    )
    plan = Plan(
        target_m=np.stack([p.target_m for _, p in runs]),
        has_target=np.stack([p.has_target for _, p in runs]),
        speed_mps=np.stack([p.speed_mps for _, p in runs]),
        planned_vs_mps=np.stack([p.planned_vs_mps for _, p in runs]),
    )
    ranges = np.array([100.0, 100.0, 20.0]) * NM
    batched, _ = commands(stack, plan, params, np.stack([u_max] * 3), ranges)
    np.testing.assert_allclose(batched[:2], np.stack(alone[:2]), atol=1e-12)
    short = commands(*runs[2], replace(params, range_m=20.0 * NM), u_max)[0]
    np.testing.assert_allclose(batched[2], short, atol=1e-12)
