"""Fly scenarios with an earlier commit and with the working tree, and compare every report
byte for byte (run.csv's wall-clock lines aside): "results are unchanged" as a command.

    python tools/compare_reports.py [--rev HEAD~1] [--model pointmass] scenarios/headon.toml ...

The earlier commit is checked out in a temporary git worktree and flown from there (its own
code first on the path); the reports of both go to a temporary folder. Prints one line per
scenario (``same`` or the files that differ) and exits 1 if any differ.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def fly(code: Path, scenario: Path, out: Path, model: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(code)}
    cmd = [sys.executable, "-m", "acas_fdm.cli", "fly", str(scenario.resolve()), "--out",
           str(out), "--quiet", "--model", model]  # fmt: skip
    proc = subprocess.run(cmd, cwd=code, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{scenario} at {code}: exit {proc.returncode}: {proc.stderr[-400:]}")


def same_text(a: Path, b: Path) -> bool:
    if a.name != "run.csv":
        return filecmp.cmp(a, b, shallow=False)

    def lines(p: Path) -> list[str]:
        return [x for x in p.read_text().splitlines() if not x.startswith("wall")]

    return lines(a) == lines(b)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="+", type=Path)
    ap.add_argument("--rev", default="HEAD~1", help="the earlier commit (default HEAD~1)")
    ap.add_argument("--model", default="pointmass")
    args = ap.parse_args()
    differ = False
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "-f", str(base), args.rev],
                       cwd=ROOT, check=True, capture_output=True)  # fmt: skip
        try:
            for sc in args.scenarios:
                a, b = Path(tmp) / "a" / sc.stem, Path(tmp) / "b" / sc.stem
                fly(base, sc, a, args.model)
                fly(ROOT, sc, b, args.model)
                names = sorted({p.name for p in a.iterdir()} | {p.name for p in b.iterdir()})
                bad = [n for n in names if not ((a / n).exists() and (b / n).exists())]
                bad += [n for n in names if n not in bad and not same_text(a / n, b / n)]
                differ |= bool(bad)
                print(f"{sc}: {'same' if not bad else 'differ: ' + ', '.join(bad)}")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT,
                           check=False, capture_output=True)  # fmt: skip
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
