"""Bad input gives a clear Python exception, not a crash."""
import subprocess

import numpy as np
import pytest

import itasc


@pytest.fixture(scope="module")
def task(source):
    return itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))


@pytest.fixture()
def ctrl(task):
    return itasc.Controller(task)


def test_wrong_size_names_expected_and_got(ctrl, task):
    n, m = len(task.joint_names), len(task.measurement_names)
    with pytest.raises(ValueError, match=rf"q: expected {n} values \(one per joint\), got {n + 1}"):
        ctrl.step(0.0, np.zeros(n + 1))
    with pytest.raises(ValueError, match=rf"z: expected {m} values \(one per measurement\), got 1"):
        ctrl.step(0.0, task.q0, np.zeros(1))
    with pytest.raises(ValueError, match=r"q: expected a 1-D array of 6 values .*shape \(2, 3\)"):
        ctrl.step(0.0, np.zeros((2, 3)))


def test_dtype(ctrl, task):
    with pytest.raises(TypeError, match="complex128 cannot be cast safely to float64"):
        ctrl.step(0.0, task.q0.astype(complex))
    with pytest.raises(TypeError, match="cannot be cast safely"):
        ctrl.step(0.0, ["a"] * 6)
    # Safe casts are taken: integers, float32, lists, F-ordered or strided views.
    q = task.q0
    qdot64, _ = itasc.Controller(task).step(0.0, q)
    q32 = q.astype(np.float32)
    qdot32, _ = itasc.Controller(task).step(0.0, q32)
    qdot32_as64, _ = itasc.Controller(task).step(0.0, q32.astype(np.float64))
    np.testing.assert_array_equal(qdot32, qdot32_as64)
    qdot_list, _ = itasc.Controller(task).step(0.0, list(q))
    np.testing.assert_array_equal(qdot64, qdot_list)
    strided = np.repeat(q, 2)[::2]
    qdot_strided, _ = itasc.Controller(task).step(0.0, strided)
    np.testing.assert_array_equal(qdot64, qdot_strided)
    itasc.Controller(task).step(0.0, np.zeros(6, dtype=np.int64))


def test_nan(ctrl, task, source):
    q = task.q0.copy()
    q[2] = np.nan
    with pytest.raises(ValueError, match=r"q\[2\] is not finite"):
        ctrl.step(0.0, q)
    with pytest.raises(ValueError, match="t: expected a finite time"):
        ctrl.step(float("inf"), task.q0)
    robot = itasc.Robot.from_urdf(str(source / "models/puma560.urdf"))
    with pytest.raises(ValueError, match=r"q\[2\] is not finite"):
        robot.jacobian(q)
    # NaN in z means "no reading" (C++ contract): accepted, and counted as skipped.
    z = np.full(len(task.measurement_names), np.nan)
    qdot, status = ctrl.step(0.0, task.q0, z)
    assert np.all(np.isfinite(qdot)) and status.estimator["skipped"] == len(z)


def test_missing_file(tmp_path):
    with pytest.raises(itasc.ConfigError, match=str(tmp_path / "nope.yaml")):
        itasc.load_task(str(tmp_path / "nope.yaml"))
    with pytest.raises(itasc.ConfigError, match="nope.urdf"):
        itasc.Robot.from_urdf(str(tmp_path / "nope.urdf"))
    assert issubclass(itasc.ConfigError, ValueError)


def test_online_references_refuse_bad_input(ctrl, task):
    with pytest.raises(ValueError, match=r"no constraint 'nope' \(the task's constraints: " + task.constraint_names[0]):
        ctrl.set_target("nope", 0.1)
    with pytest.raises(ValueError, match="refused"):
        ctrl.set_target(task.constraint_names[0], float("nan"))
    with pytest.raises(ValueError, match="refused"):
        ctrl.set_gain(task.constraint_names[0], -1.0)
    with pytest.raises(ValueError, match="refused"):
        ctrl.set_weight(task.constraint_names[0], 0.0)


def test_simulator_options(task):
    with pytest.raises(itasc.ConfigError, match="duration -1"):
        itasc.Simulator(task, duration=-1.0)
    sim = itasc.Simulator(task, duration=0.002)
    sim.run()
    with pytest.raises(ValueError, match="the run has ended"):
        sim.step()
    with pytest.raises(ValueError, match="own controller"):
        sim.measure()


def bad_task_sample(source):
    files = sorted((source / "tests/data/bad_tasks").glob("*.yaml"))
    assert len(files) >= 40
    return files[::6]  # 14 of them, spread over the alphabet


def test_bad_task_files_give_the_cli_message(source, cli):
    for f in bad_task_sample(source):
        r = subprocess.run([cli, "check", str(f)], capture_output=True, text=True)
        assert r.returncode == 2, (f, r.stdout, r.stderr)
        cli_message = r.stderr.strip().removeprefix("itasc: error: ")
        with pytest.raises(itasc.ConfigError) as e:
            itasc.Simulator(itasc.load_task(str(f)))
        assert str(e.value) == cli_message, f
        with pytest.raises(itasc.ConfigError) as e:  # the same from text, named as the file
            itasc.Simulator(itasc.task_from_yaml(f.read_text(), base_dir=str(f.parent), source=str(f)))
        assert str(e.value) == cli_message, f
