"""Scenarios read, edited, checked and saved from Python, with the command line's errors."""

import re

import pytest
import talus
from conftest import SCENARIOS


def test_values_read_and_set_by_sweep_paths_and_saved_with_the_comments(tmp_path):
    sc = talus.Scenario.load(SCENARIOS / "heap-50.ron")
    # The values heap-50.ron states (s, counts, the clay-clay friction coefficient).
    assert sc["dt"] == 1e-5
    assert sc["bodies[0].counts"] == (5, 2, 5)
    assert sc["contacts[materials=clay,clay].params.mu"] == 0.86
    assert sc["shapes.brick"] == {"RoundedBox": {"size": (0.031, 0.015, 0.008), "radius": 0.001}}
    sc["dt"] = 2e-5
    sc["contacts[materials=clay,clay].params.mu"] = 0.5
    sc["bodies[Lattice].velocity"] = (0.0, -1.0, 0.0)  # a field the file leaves out: added
    sc["name"] = "heap-edited"
    bodies, critical = sc.check()
    assert bodies == 50
    # Doubling dt leaves the critical step (a property of mass and stiffness) unchanged and
    # still above dt: 2e-5 < 7.1e-5 s.
    assert critical > sc["dt"]
    path = tmp_path / "edited.ron"
    sc.save(path)
    again = talus.Scenario.load(path)
    assert again["dt"] == 2e-5 and again["name"] == "heap-edited"
    assert again["bodies[Lattice].velocity"] == (0.0, -1.0, 0.0)
    assert again["contacts[materials=clay,clay].params.mu"] == 0.5
    # Everything not edited is kept byte for byte: the leading comment, the other pair's law.
    text = path.read_text()
    original = (SCENARIOS / "heap-50.ron").read_text()
    assert text.splitlines()[:2] == original.splitlines()[:2]
    assert "(kn: 1e5, en2: 0.53, kt_over_kn: 0.42, mu: 0.46)" in text


def test_errors_name_file_line_and_column_as_the_command_line():
    sc = talus.Scenario.load(SCENARIOS / "heap-50.ron")
    line = 1 + next(k for k, l in enumerate(sc.text.splitlines()) if l.strip().startswith("dt:"))
    column = 1 + sc.text.splitlines()[line - 1].index("dt:")
    sc["dt"] = -1.0  # parses: a number; the check refuses it
    with pytest.raises(talus.ScenarioError) as e:
        sc.check()
    assert (e.value.line, e.value.column, e.value.entry) == (line, column, "dt")
    assert str(e.value) == (
        f"{sc.path}:{line}:{column}: dt: must be a positive number of seconds, got -1"
    )
    # A value of the wrong type is refused when set, at its place, and nothing changes.
    with pytest.raises(talus.ScenarioError) as e:
        sc["output_interval"] = "often"
    assert re.match(rf"{re.escape(str(sc.path))}:\d+:\d+: ", str(e.value))
    assert sc["output_interval"] == 0.01
    # An unknown path says what exists there.
    with pytest.raises(KeyError, match="no such field"):
        sc["preparation_of.x"]
    with pytest.raises(KeyError, match='"brick"'):
        sc["shapes.stone.radius"]


def test_a_syntax_error_is_placed_in_the_text():
    with pytest.raises(talus.ScenarioError) as e:
        talus.Scenario.parse('Scenario(\n  name: "x",\n  dt: ,\n)\n', path="bad.ron")
    assert e.value.file == "bad.ron" and e.value.line == 3
