"""Settings for every pytest run of the repository (src/ unit tests and tests/ rostests).

Hypothesis: the property tests are derandomized (each test's examples come from a seed
derived from the test itself, no example database), so that two runs of the same code test
the same cases and a failure is a failure of the code, not of the draw; and they have no
deadline (hypothesis' default of 200 ms per example failed test_inverse at 307 ms while
the 2 cores were shared: a verdict on the load, not on the code). Set
EUROC_HYPOTHESIS_PROFILE=explore for a randomized run that hunts for new cases (and keeps
what it finds in .hypothesis/).
"""

from __future__ import annotations

import os

try:
    from hypothesis import settings
except ImportError:  # the rostests' own environment need not have it
    settings = None

if settings is not None:
    settings.register_profile("derandomized", derandomize=True, database=None, deadline=None)
    settings.register_profile("explore", derandomize=False)
    settings.load_profile(os.environ.get("EUROC_HYPOTHESIS_PROFILE", "derandomized"))
