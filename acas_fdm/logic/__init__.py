"""The symmetrical-force-field (SFF) logic: pure numpy on all aircraft at once.

This package imports nothing of JSBSim, files, the CLI or the simulation (an
import-linter contract in ``pyproject.toml``, checked in CI). SI units only.
"""

from acas_fdm.logic.params import LogicParams, Resolver

__all__ = ["LogicParams", "Resolver"]
