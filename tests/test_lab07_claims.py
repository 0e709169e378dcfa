"""Lab 07's claims hold for the variations the lab suggests: other seeds, and the default noise.

The lab's own cells run here, from its first cell to the map comparison, with NOISE and SEED
changed as a student would change them. A run takes 20-40 s, so the suite tries a few seeds of
each noise setting; TURTLELAB_CLAIM_SEEDS=20 tries 20 of each (about 15 minutes on two cores).
"""

import json
import os
import warnings
from pathlib import Path

import pytest

from turtlelab.sim import SimNoise

pytestmark = pytest.mark.slow  # a lab's cells over many seeds: the suite runs them, the other interpreters skip them

LAB = Path(__file__).resolve().parents[1] / "labs" / "07_mapping.ipynb"
N_SEEDS = int(os.environ.get("TURTLELAB_CLAIM_SEEDS", "2"))
NOISES = {
    "poorly calibrated (the lab's)": SimNoise(wheel_radius_error=0.01, half_track_error=0.02, gyro_bias_radps=0.005),
    "default (NOISE = True)": True,
}


def _scenario_cells() -> list[str]:
    """The lab's code cells up to and including the map comparison."""
    cells = [c for c in json.loads(LAB.read_text())["cells"] if c["cell_type"] == "code"]
    sources = ["".join(c["source"]) for c in cells]
    last = next(i for i, s in enumerate(sources) if "q_slam = map_quality(slam.grid, world)" in s)
    return sources[: last + 1]


@pytest.mark.parametrize("seed", range(2, 2 + N_SEEDS))
@pytest.mark.parametrize("noise", list(NOISES), ids=["calibrated-badly", "default-noise"])
def test_the_labs_asserted_claims_hold(noise, seed, capsys):
    first, *rest = _scenario_cells()
    namespace: dict = {}
    exec(first, namespace)
    namespace["NOISE"], namespace["SEED"] = NOISES[noise], seed  # what a student edits in the first cell
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*non-interactive.*")  # plt.show() on the Agg backend
        for source in rest:
            exec(source, namespace)  # the lab's asserts raise here, with their words, if a claim fails
    # the claims were checked, not skipped: either the strong branch or the printed low-drift reading ran
    assert "drifted" in namespace
    if not namespace["drifted"]:
        assert "odometry drifted only" in capsys.readouterr().out
