"""Shared fixtures: the repository's scenarios, and one small run folder made once."""

from pathlib import Path

import numpy as np
import pytest
import talus

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"
GRAVITY = (0.0, -9.81, 0.0)  # m/s^2, the schema's default, which these scenarios keep


@pytest.fixture(scope="session")
def slope_run(tmp_path_factory):
    """test-slope-small (108 bricks down a 45 deg slope) cut to 0.1 s, run with a Python
    observer recording the kinetic and potential energy from the views at each output time."""
    sc = talus.Scenario.load(SCENARIOS / "test-slope-small.ron")
    sc["duration"] = 0.1
    sc["observers[name=frames].params.interval"] = 0.05
    seen = []

    def energies(view):
        b = view.bodies
        m, v, w = b.masses, b.velocities, b.angular_velocities
        # The angular velocity in each body's principal frame: w_body = R^T w, R from the
        # quaternion (w, x, y, z) of its orientation.
        q = b.orientations
        w_body = np.einsum("nji,nj->ni", rotation_matrices(q), w)
        seen.append(
            dict(
                time=view.time,
                kinetic=0.5 * (m[:, None] * v**2).sum(axis=0),
                rotation=0.5 * (b.inertia * w_body**2).sum(),
                potential=-(m * (b.positions @ np.array(GRAVITY))).sum(),
                contacts=len(view.contacts.normal_forces),
            )
        )

    out = tmp_path_factory.mktemp("slope") / "run"
    run = talus.run(sc, out=out, threads=2, quiet=True, observers=[energies])
    return run, seen


def rotation_matrices(q):
    """(n, 3, 3) rotation matrices of unit quaternions q (n, 4) written (w, x, y, z)."""
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )
