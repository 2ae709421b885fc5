"""The worked script of docs/python.md, run on a small run folder."""

import re
import types

import numpy as np
import pytest
from conftest import REPO


def worked_script():
    """The script's code, taken from docs/python.md as a module."""
    text = (REPO / "docs" / "python.md").read_text()
    code = re.search(r"```python\n(# baseline_figures\.py.*?)```", text, re.S).group(1)
    module = types.ModuleType("baseline_figures")
    exec(compile(code, "docs/python.md", "exec"), module.__dict__)
    return module


def test_the_energy_figure_stacks_to_the_energy_released(slope_run):
    run, _ = slope_run
    script = worked_script()
    t, layers = script.energy_shares(run)
    top = np.sum(list(layers.values()), axis=0)
    # Potential above its lowest + kinetic + stored + dissipated is the released energy plus
    # the balance error at every time: 100 % within the budget's closure (1e-3 of it).
    np.testing.assert_allclose(top, 100.0, atol=0.1)
    assert len(t) == len(top) == 11
    # All four kinds of dissipation of the paper are found in the columns, each positive.
    assert all(layers[f"dissipated, {k}"][-1] > 0 for k in
               ("brick-support friction", "brick-brick friction",
                "brick-brick normal", "brick-support normal"))


def test_the_deposit_plan_holds_the_kept_bricks(slope_run):
    run, _ = slope_run
    loops, (x, z), (x0, x1, z0, z1) = worked_script().deposit_plan(run)
    assert loops and len(x) == 108
    inside = (x >= x0 - 1e-9) & (x <= x1 + 1e-9) & (z >= z0 - 1e-9) & (z <= z1 + 1e-9)
    # The report's extents come from the kept bricks: each kept brick is inside the box.
    assert inside.sum() >= run.deposit["bricks_kept"]


def test_the_script_draws_both_figures(slope_run):
    pytest.importorskip("matplotlib")
    run, _ = slope_run
    energy, plan = worked_script().main(run.path)
    assert energy.stat().st_size > 10_000 and plan.stat().st_size > 10_000
