"""The short summary table printed in the terminal after a run."""

from __future__ import annotations

from pathlib import Path

from acas_fdm.simulation import RunResult


def print_summary(result: RunResult, out_dir: Path | None) -> None:
    print(
        f"{result.name}: {result.status}, {result.model}, resolver {result.resolver}, "
        f"{result.simulated_s:g} s simulated in {result.wall_s:.1f} s"
    )
    print(
        f"  losses of separation: {result.los} pair(s) ({result.los_events} events); "
        f"NMAC: {result.nmac}; protection-volume entries: {result.conflicts}; "
        f"min separation {result.min_sep_nm:.2f} NM"
    )
    header = f"  {'aircraft':<10} {'type':<6} {'planned':>8} {'flown':>8} {'dev %':>6} "
    header += f"{'reached':>7} {'bank':>5} {'n max':>6} {'vs max':>7} {'avoid s':>7} "
    header += f"{'rev b/v':>7}"
    print(header)
    for a in result.aircraft:
        print(
            f"  {a.aircraft_id:<10} {a.type_name:<6} {a.planned_nm:8.1f} {a.flown_nm:8.1f} "
            f"{a.deviation_pct:6.2f} {'yes' if a.reached else 'no':>7} {a.max_bank_deg:5.1f} "
            f"{a.max_load_factor:6.3f} {a.max_vs_fpm:7.0f} {a.avoiding_s:7.0f} "
            f"{f'{a.bank_reversals}/{a.vs_reversals}':>7}"
        )
    if out_dir is not None:
        print(f"  reports: {out_dir}/")
