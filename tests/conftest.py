"""Test configuration: make the project root importable when running from a checkout.

Hypothesis draws new examples on every run on a developer's machine (so a run can find a new
counterexample); with ``CI`` set in the environment (as CI runs ``.ci/run``) the ``ci`` profile
derandomizes the draws, so a CI result depends on the code alone, not on the day's seed.
"""

import os
import sys

from hypothesis import settings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
