"""Simulations stepped from Python: arrays with their shapes and SI units checked against
closed forms, the contact forces against the weight, the energy budget, checkpoints."""

import numpy as np
import pytest
import talus
from conftest import GRAVITY, SCENARIOS

# One brick (31 x 15 x 8 mm, 1 mm rounding, clay 1700 kg/m3) above a board, lying flat: its
# 8 mm axis is turned onto Y. Without the board it falls freely.
BRICK = """Scenario(
    name: "one-brick",
    dt: 1e-5,
    duration: 1.0,
    output_interval: 0.01,
    materials: [(name: "clay", density: 1700.0), (name: "forex")],
    shapes: {
        "brick": RoundedBox(size: (0.031, 0.015, 0.008), radius: 0.001),
        "board": Board(length: 1.0, width: 1.0, radius: 0.001),
    },
    supports: [(name: "floor", shape: "board", material: "forex", position: (0.0, 0.0, 0.0))],
    bodies: [Body(shape: "brick", material: "clay", position: (0.0, 0.006, 0.0),
                  orientation: AxisAngle(axis: (1.0, 0.0, 0.0), degrees: 90.0),
                  velocity: (0.3, 0.0, 0.0))],
    contacts: [(materials: ("clay", "forex"), law: "bilinear",
                params: (kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46))],
)
"""


def brick_mass():
    """Mass (kg) of the rounded brick: core a x b x c swept by r (the volume of a sphero-box:
    core + face slabs + edge quarter-cylinders + corner sphere eighths)."""
    a, b, c, r = 0.029, 0.013, 0.006, 0.001
    v = a * b * c + 2 * r * (a * b + b * c + c * a) + np.pi * r**2 * (a + b + c)
    v += 4 / 3 * np.pi * r**3
    return 1700.0 * v


def test_free_fall_follows_the_closed_form_in_si_units():
    sc = talus.Scenario.parse(BRICK)
    sc["supports"] = []  # no floor: a free fall
    sc["contacts"] = []
    sim = talus.Simulation(sc, threads=1)
    steps = 1000
    sim.advance(steps)
    t = steps * 1e-5
    assert sim.time == pytest.approx(t, rel=1e-12) and sim.steps == steps
    b = sim.bodies()
    assert b.positions.shape == (1, 3) and b.orientations.shape == (1, 4)
    assert b.velocities.shape == (1, 3) and b.masses.shape == (1,) and b.ids.shape == (1,)
    # Velocity-Verlet is exact under a constant acceleration: only rounding (1e-16 m per step
    # over 1000 steps) separates it from x0 + v0 t + g t^2 / 2.
    g = np.array(GRAVITY)
    expect = np.array([0.0, 0.006, 0.0]) + np.array([0.3, 0.0, 0.0]) * t + 0.5 * g * t * t
    np.testing.assert_allclose(b.positions[0], expect, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.velocities[0], [0.3, g[1] * t, 0.0], rtol=0, atol=1e-12)
    # A unit quaternion, unchanged with no torque and no spin.
    assert np.linalg.norm(b.orientations[0]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(b.angular_velocities, 0.0, atol=1e-15)
    # kg: the sphero-box volume in closed form; the scenario's mass comes from a quadrature of
    # the shape on 256 cells a side, which resolves the 1 mm rounding to about 1e-4 (8e-5 low
    # here): 2e-4.
    assert b.masses[0] == pytest.approx(brick_mass(), rel=2e-4)
    np.testing.assert_allclose(sim.positions, b.positions)


def test_a_resting_brick_is_held_by_its_weight_and_forces_add_up():
    sim = talus.Simulation(talus.Scenario.parse(BRICK), threads=1)
    sim.advance(30000)  # 0.3 s: the bounce has died out (en2 = 0.53 at every impact)
    b, c = sim.bodies(), sim.contacts()
    m = b.masses[0]
    assert len(c.normal_forces) >= 3  # a flat face on a board: several contact points
    assert c.points.shape == (len(c.overlaps), 3) and c.tangential_forces.shape == c.points.shape
    assert np.all(c.support_i | c.support_j)
    # At rest the contact points carry the weight m g (N): the vertical force from the board,
    # to 1e-6 (what is left of the sliding and rocking after 0.3 s, which decays exponentially
    # at every bounce: 4e-12 here).
    on_brick = np.where(c.support_i, -1.0, 1.0)[:, None] * (
        c.normal_forces[:, None] * c.normals + c.tangential_forces
    )
    assert on_brick.sum(axis=0)[1] == pytest.approx(-m * GRAVITY[1], rel=1e-6)
    # The net contact force on the body is the sum of its contact points' forces (N).
    np.testing.assert_allclose(b.forces[0], on_brick.sum(axis=0), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.velocities, 0.0, atol=1e-6)  # m/s: at rest
    assert sim.supports().names == ["floor"]


def heap(threads=2):
    """heap-50 thrown at its board at 1 m/s, so that it impacts within a few hundred steps."""
    sc = talus.Scenario.load(SCENARIOS / "heap-50.ron")
    sc["bodies[Lattice].velocity"] = (0.0, -1.0, 0.0)
    return talus.Simulation(sc, threads=threads)


def test_the_energy_budget_closes_while_bricks_hit_the_board():
    sim = heap()
    start = sim.budget()
    sim.advance(3000)
    b = sim.budget()
    assert b["dissipation"].shape == (len(b["pairs"]), 3)
    assert b["dissipated"] == pytest.approx(b["dissipation"].sum(), rel=1e-12)
    assert b["dissipated"] > 1e-3  # J: impacts happened
    assert b["time"] == pytest.approx(0.03)
    total = b["potential"] + b["kinetic"].sum() + b["kinetic_rotation"]
    total += b["stored_elastic"] + b["dissipated"]
    assert total == pytest.approx(b["total"], rel=1e-12)
    assert b["balance_error"] == pytest.approx(b["total"] - start["total"], abs=1e-12)
    # The project's criterion (docs/validation.md): the balance error under 1e-3 of the energy
    # released; velocity-Verlet's error at dt = 1/7 of the critical step is about 1e-4.
    assert abs(b["balance_error"]) < 1e-3 * b["released"]


def test_checkpoints_and_thread_counts_give_bit_identical_states(tmp_path):
    sim = heap()
    sim.advance(1000)
    sim.save_checkpoint(tmp_path / "c.json")
    sim.advance(1000)
    first = sim.bodies()
    sim.restore(tmp_path / "c.json")
    assert sim.steps == 1000
    sim.advance(1000)
    again = sim.bodies()
    np.testing.assert_array_equal(first.positions, again.positions)
    np.testing.assert_array_equal(first.angular_velocities, again.angular_velocities)
    one = heap(threads=1)
    one.advance(2000)
    np.testing.assert_array_equal(one.positions, first.positions)


def test_python_observers_are_called_every_n_steps_with_views():
    sim = heap()
    calls = []
    sim.observe(lambda v: calls.append((v.steps, v.time, v.bodies.positions.shape)), every=250)
    sim.advance(600)
    sim.advance(400)
    assert [s for s, _, _ in calls] == [250, 500, 750, 1000]
    assert all(t == pytest.approx(s * 1e-5) and shape == (50, 3) for s, t, shape in calls)
    with pytest.raises(ValueError):
        sim.observe(print, every=0)
