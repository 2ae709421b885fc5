"""Runs from Python and run folders read back; a Python observer against the Rust one."""

import numpy as np
import pytest
import talus
from conftest import REPO


def test_a_python_observer_measures_what_the_energy_observer_writes(slope_run):
    run, seen = slope_run
    e = run.energy
    assert len(seen) == 10  # every output time (0.01 s) of 0.1 s, after the steps
    assert max(s["contacts"] for s in seen) > 0
    rows = {round(t, 6): k for k, t in enumerate(e["time_s"])}
    for s in seen:
        k = rows[round(s["time"], 6)]
        want = [e["kinetic_x_J"][k], e["kinetic_y_J"][k], e["kinetic_z_J"][k]]
        # energy.csv keeps 10 significant digits (5e-10 relative rounding); the sums in
        # Python and Rust differ in order only (1e-16 relative): 2e-9 relative is both.
        np.testing.assert_allclose(s["kinetic"], want, rtol=2e-9, atol=1e-15)
        assert s["rotation"] == pytest.approx(e["kinetic_rotation_J"][k], rel=2e-9, abs=1e-15)
        assert s["potential"] == pytest.approx(e["potential_J"][k], rel=2e-9)
    # The bricks gained kinetic energy from the fall: the comparison is not of zeros.
    assert seen[-1]["kinetic"].sum() > 1e-2


def test_the_run_folder_reads_back_as_tables(slope_run):
    run, _ = slope_run
    s = run.summary
    assert s["steps"] == 10000 and s["bricks"] == 108
    assert s["simulated_s"] == pytest.approx(0.1)
    e = run.energy
    assert len(e["time_s"]) == 11  # t = 0 and every 0.01 s
    # The balance closes in the file as well: |error| < 1e-3 of the energy released.
    released = e["potential_J"][0] - min(e["potential_J"])
    assert max(abs(x) for x in e["balance_error_J"]) < 1e-3 * released
    assert set(run.front.keys()) >= {"time_s", "x_front_m", "v_front_m_per_s"}
    assert "x_min_m" in run.slices
    np.testing.assert_allclose(run.frame_times, [0.0, 0.05, 0.1])
    f = run.frame(0.06)  # the nearest frame: 0.05 s
    assert len(f["id"]) == 108 and {"x", "y", "z", "qw", "vx", "wz"} <= set(f.keys())
    # Unit quaternions, as the frames observer writes them (8 decimals).
    q = np.stack([np.asarray(f[c]) for c in ("qw", "qi", "qj", "qk")], axis=1)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-7)
    d = run.deposit
    assert d["bricks_kept"] + d["bricks_excluded"] == 108
    # Without pandas: dicts of numpy arrays holding the same numbers.
    raw = talus.open_run(run.path, pandas=False)
    assert isinstance(raw.energy, dict)
    np.testing.assert_array_equal(raw.energy["potential_J"], np.asarray(e["potential_J"]))
    with pytest.raises(FileNotFoundError, match="talus sweep"):
        run.comparison


def test_a_sweep_comparison_reads_back_as_the_readme_states():
    # The five pours of the full baseline kept in docs/baseline-run: the README gives their
    # runout L as 100.4 +- 3.0 cm (mean and sample standard deviation).
    c = talus.open_run(REPO / "docs" / "baseline-run", pandas=False).comparison
    assert list(c["variant"]) == ["paper"] * 5
    assert c["at_rest"].dtype == bool
    assert np.mean(c["L_cm"]) == pytest.approx(100.4, abs=0.05)
    assert np.std(c["L_cm"], ddof=1) == pytest.approx(3.0, abs=0.05)


def test_a_failing_observer_stops_the_run_with_its_own_error(tmp_path):
    sc = talus.Scenario.load(REPO / "scenarios" / "heap-50.ron")
    sc["duration"] = 0.02

    def broken(view):
        raise ZeroDivisionError("on purpose")

    with pytest.raises(ZeroDivisionError, match="on purpose"):
        talus.run(sc, out=tmp_path / "r", quiet=True, observers=[broken])
    sc["dt"] = 1.0  # far above the critical step: refused before anything runs, as `talus
    # run` refuses it (exit code 2), the message at the place of `dt` in the file
    with pytest.raises(talus.RunError, match=r"heap-50.ron:5:5: dt: time step dt = 1e0 s") as e:
        talus.run(sc, out=tmp_path / "r2", quiet=True)
    assert e.value.exit_code == 2 and not (tmp_path / "r2" / "summary.json").exists()
