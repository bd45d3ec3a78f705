"""Test configuration: in CI (``CI`` set) hypothesis draws its examples
deterministically, so a CI run is reproducible; locally it explores new ones."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
