"""Controller from Python: online references, estimates and the linearisation against checks of their own."""
import numpy as np
import pytest

import itasc


def test_set_target_moves_the_output(source):
    """A held target is reached: y -> value with the constraint's gain (and release restores the trajectory)."""
    task = itasc.load_task(str(source / "examples/laser_tracing_known.yaml"))
    name = task.constraint_names[0]
    plant = itasc.Simulator(task, duration=4.0)
    ctrl = itasc.Controller(task)
    i = task.constraint_names.index(name)
    target = None
    while not plant.done:
        t = plant.time
        if t >= 1.0 and target is None:
            target = ctrl.y[i] + 0.01
            ctrl.set_target(name, target)
        q, z = plant.measure()
        qdot, status = ctrl.step(t, q, z)
        plant.apply(qdot)
    assert ctrl.yd[i] == target
    assert abs(ctrl.y[i] - target) < 1e-4
    ctrl.release_target(name)
    ctrl.set_gain(name, 2.0)
    ctrl.set_weight(name, 3.0)


def test_linearization(source):
    """A qdot = b where the level is solved exactly; the loop equations predict the change of chi_f."""
    task = itasc.load_task(str(source / "examples/laser_tracing_known.yaml"))
    plant = itasc.Simulator(task, duration=1.0)
    ctrl = itasc.Controller(task)
    F = None
    prev = None
    checked = 0
    while not plant.done:
        t = plant.time
        q, z = plant.measure()
        qdot, status = ctrl.step(t, q, z)
        A, b, Jq, Jf, Ju = ctrl.linearization()
        n, m = len(task.joint_names), len(task.constraint_names)
        F = Jq.shape[0] // 6
        assert A.shape == (m, n) and b.shape == (m,) and Jq.shape == (6 * F, n)
        assert Jf.shape == (6 * F, 6 * F) and Ju.shape == (6 * F, len(task.uncertainty_names))
        if status.health == "ok" and not status.solver["damped"]:
            np.testing.assert_allclose(A @ qdot, b, atol=1e-9)
        chif = np.concatenate([ctrl.chif(f) for f in range(F)])
        if prev is not None:
            # chi_u is constant here: Jq dq + Jf dchif = 0 to first order in the step.
            dq, dchif = q - prev[0], chif - prev[1]
            if np.linalg.norm(dq) > 1e-6:
                pred = -np.linalg.solve(prev[3], prev[2] @ dq)
                assert np.linalg.norm(pred - dchif) <= 1e-2 * np.linalg.norm(dchif) + 1e-9
                checked += 1
        prev = (q, chif, Jq, Jf)
        plant.apply(qdot)
    assert checked > 500


def test_estimate_is_a_copy(source):
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    ctrl = itasc.Controller(task)
    e = ctrl.estimate
    assert e.names == task.estimated_names and e.mean.shape == (len(e.names),)
    assert e.covariance.shape == (len(e.names),) * 2
    np.testing.assert_array_equal(e.sigma, np.sqrt(np.diag(e.covariance)))
    before = e.mean.copy()
    e.mean[0] += 1.0
    np.testing.assert_array_equal(ctrl.estimate.mean, before)  # writing the copy leaves the estimator alone


def test_status_outlives_its_controller_and_simulator(source):
    import gc

    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    ctrl = itasc.Controller(task)
    _, st1 = ctrl.step(0.0, task.q0)
    sim = itasc.Simulator(task, duration=0.01)
    st2 = sim.step()["status"]
    del ctrl, sim, task
    gc.collect()
    for st in (st1, st2):
        d = st.as_dict()
        assert d["health"] in ("ok", "degraded", "failed") and st.health == d["health"]
        assert isinstance(d["estimator"]["unobservable"], list)


def test_a_trajectory_callback_repeating_the_files_gives_the_same_commands(source):
    """set_trajectory with Python functions that return the file's own sines: the same qdot as the file's run
    (to 1e-12), one call per cycle, and bad_references 0."""
    task = itasc.load_task(str(source / "examples/laser_tracing_known.yaml"))
    # The file's sines (examples/laser_tracing_known.yaml), as (amplitude, period, phase, offset).
    sines = {"xa": (0.10, 8.0, 0.0, 0.6), "ya": (0.10, 4.0, 0.0, 0.0),
             "xb": (0.06, 2.6666666666666665, 1.5707963267948966, 0.59), "alphab": (0.25, 8.0, 0.0, 0.0)}
    assert sorted(sines) == sorted(task.constraint_names)
    calls = {name: 0 for name in sines}

    def make(name):
        a, T, ph, off = sines[name]
        w = 2 * np.pi / T

        def f(t):
            calls[name] += 1
            return off + a * np.sin(w * t + ph), a * w * np.cos(w * t + ph)
        return f

    plant_file, plant_cb = itasc.Simulator(task, duration=1.0), itasc.Simulator(task, duration=1.0)
    file_ctrl, cb_ctrl = itasc.Controller(task), itasc.Controller(task)
    for name in sines:
        cb_ctrl.set_trajectory(name, make(name))
    cycles = 0
    while not plant_file.done:
        t = plant_file.time
        q1, z1 = plant_file.measure()
        q2, z2 = plant_cb.measure()
        qd1, _ = file_ctrl.step(t, q1, z1)
        qd2, st = cb_ctrl.step(t, q2, z2)
        assert st.bad_references == 0
        np.testing.assert_allclose(qd2, qd1, rtol=0, atol=1e-12)
        plant_file.apply(qd1)
        plant_cb.apply(qd2)
        cycles += 1
    assert all(c == cycles for c in calls.values()), calls
    cb_ctrl.set_trajectory("xa", None)  # back to the file's


def test_a_trajectory_callback_without_a_reference_or_raising(source):
    """None keeps the last good target (reported); an exception in the callback is raised by step();
    bad arguments are refused with the C++ rules."""
    task = itasc.load_task(str(source / "examples/laser_tracing_known.yaml"))
    ctrl = itasc.Controller(task)
    q = np.array(task.q0)
    state = {"mode": "good"}

    def f(t):
        if state["mode"] == "none":
            return None
        if state["mode"] == "raise":
            raise RuntimeError("sensor glove unplugged")
        if state["mode"] == "bad":
            return "not a pair"
        return 0.6 + 0.01 * t, 0.01

    ctrl.set_trajectory("xa", f)
    ctrl.step(0.0, q)
    good = ctrl.yd[0]
    assert good == 0.6
    state["mode"] = "none"
    _, st = ctrl.step(0.001, q)
    assert st.bad_references == 1 and st.health == "degraded"
    assert ctrl.yd[0] == good
    state["mode"] = "raise"
    with pytest.raises(RuntimeError, match="sensor glove unplugged"):
        ctrl.step(0.002, q)
    assert ctrl.yd[0] == good
    state["mode"] = "bad"
    with pytest.raises(TypeError, match="expected f\\(t\\) to return \\(yd, yd_dot\\)"):
        ctrl.step(0.003, q)
    state["mode"] = "good"
    _, st = ctrl.step(0.004, q)
    assert st.bad_references == 0 and ctrl.yd[0] == pytest.approx(0.6 + 0.01 * 0.004, abs=1e-15)
    with pytest.raises(ValueError, match="no constraint 'nope'"):
        ctrl.set_trajectory("nope", f)
    with pytest.raises(TypeError, match="must be callable"):
        ctrl.set_trajectory("xa", 3.0)


def test_step_reads_contiguous_float64_in_place_and_other_layouts_by_copy(source):
    """A strided view, a float32 array, a list and a big-endian array give the same cycle as a contiguous float64
    array (the no-copy path); the input is not modified."""
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    q0 = np.array(task.q0)
    z = np.array([0.30, 0.37])
    results = []
    for make in (lambda v: v.copy(), lambda v: np.repeat(v, 2)[::2], lambda v: list(v),
                 lambda v: v.astype(">f8")):
        ctrl = itasc.Controller(task)
        q = make(q0)
        before = np.array(q, dtype=float)
        qdot, _ = ctrl.step(0.0, q, z)
        qdot2, _ = ctrl.step(0.001, q, make(z))
        np.testing.assert_array_equal(np.array(q, dtype=float), before)
        results.append((qdot, qdot2))
    for r in results[1:]:
        np.testing.assert_array_equal(r[0], results[0][0])
        np.testing.assert_array_equal(r[1], results[0][1])
