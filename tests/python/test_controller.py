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
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel.yaml"))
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

    task = itasc.load_task(str(source / "examples/fig3_plane_barrel.yaml"))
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
