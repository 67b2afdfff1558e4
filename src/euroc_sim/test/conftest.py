"""The simulation tests' fixture: `make_sim` builds simulations and closes them after."""

from __future__ import annotations

import pytest
from sim_helpers import scene

from euroc_sim.simulation import Simulation


@pytest.fixture
def make_sim(tmp_path):
    """Builds simulations logging under tmp_path and closes them after the test."""
    sims = []

    def make(scene_or_name="task1_v1", seed=0, **kwargs):
        sc = scene(scene_or_name) if isinstance(scene_or_name, str) else scene_or_name
        kwargs.setdefault("log_dir", str(tmp_path / "logs"))
        sim = Simulation(sc, seed=seed, **kwargs)
        sims.append(sim)
        return sim

    yield make
    for sim in sims:
        sim.close()
