"""Simulator from Python against the command line: the same task and seed give the same log."""
import csv
import subprocess

import numpy as np
import pytest

import itasc


# A feature's state (health_<feature>) is a name in log.csv, its FeatureState index in the module.
STATES = {"ok": 0, "degraded": 1, "dropped": 2, "re-acquiring": 3, "held": 4}


def value(text):
    return np.nan if text == "" else float(STATES.get(text, text))


def read_csv(path):
    """log.csv parsed here, independently of the module's reader: {column: array}."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for j, name in enumerate(header):
        cols[name] = np.array([value(r[j]) for r in body])
    return header, cols


def same(a, b, tol=1e-12):
    """Equal to tol, NaN where the other is NaN."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    na, nb = np.isnan(a), np.isnan(b)
    return bool(np.array_equal(na, nb) and np.all(np.abs(a[~na] - b[~nb]) <= tol))


@pytest.fixture(scope="module")
def cli_log(cli, source, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    subprocess.run([cli, "run", str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"), "--out", str(out), "--seed", "7",
                    "--quiet"], check=True)
    return read_csv(out / "log.csv")


def test_step_loop_equals_itasc_run(cli_log, source):
    header, ref = cli_log
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    sim = itasc.Simulator(task, seed=7)
    records = []
    while not sim.done:
        records.append(sim.step())
    assert len(records) == sim.cycles == len(ref["t"]) == 16001
    log = sim.log()
    # Every column of the module's log, by name, against the CLI's log.csv.
    assert log.columns == header
    for name in header:
        assert same(log[name], ref[name]), name
    # And what step() returned, cycle by cycle, against the columns it must equal.
    joints = task.joint_names
    assert same([r["t"] for r in records], ref["t"])
    rec = {k: np.array([r[k] for r in records]) for k in ("q", "qdot", "z", "true_uncertainty")}
    for k, j in enumerate(joints):
        assert same(rec["q"][:, k], ref["q_" + j]), j
        assert same(rec["qdot"][:, k], ref["qdot_" + j]), j
    for k, m in enumerate(task.measurement_names):
        assert same(rec["z"][:, k], ref["z_" + m]), m
    for k, u in enumerate(task.uncertainty_names):
        assert same(rec["true_uncertainty"][:, k], ref["true_" + u]), u
    health = {"ok": 0, "degraded": 1, "failed": 2}
    assert same([health[r["status"].health] for r in records], ref["health"])
    # The estimate at the end against the last row's est_ and sigma_ columns.
    est = sim.estimate
    assert est.names == task.estimated_names
    for k, u in enumerate(est.names):
        assert abs(est.mean[k] - ref["est_" + u][-1]) <= 1e-12
        assert abs(np.sqrt(est.covariance[k, k]) - ref["sigma_" + u][-1]) <= 1e-12
    assert log.summary is not None and log.summary["cycles"] == 16001


def test_run_equals_itasc_run_and_groups(cli_log, source, tmp_path):
    header, ref = cli_log
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    log = itasc.Simulator(task, seed=7, out=str(tmp_path / "run")).run()
    for name in header:
        assert same(log[name], ref[name]), name
    # Groups: the q_* columns as one (cycles x joints) array, named by the joints.
    assert log.names("q") == task.joint_names
    assert log["q"].shape == (16001, len(task.joint_names))
    assert same(log["q"][:, 2], ref["q_" + task.joint_names[2]])
    assert log.names("est") == task.uncertainty_names
    assert same(log["sigma"][:, 0], ref["sigma_" + task.uncertainty_names[0]])
    # The files are written as `itasc run` writes them.
    assert (tmp_path / "run" / "log.csv").exists() and (tmp_path / "run" / "summary.json").exists()
    with pytest.raises(ValueError):
        log.data[0, 0] = 1.0  # read-only: no silent aliasing
    with pytest.raises(KeyError):
        log["no_such_column"]
    # The module's log.csv reader (used should a row's values not reach the Log directly) on the
    # file just written = csv here.
    back = itasc._core._read_log(str(tmp_path / "run" / "log.csv"))
    assert back.columns == header
    for name in header:
        assert same(back[name], ref[name]), name


def test_plant_mode_with_own_controller_equals_run(source):
    """A Controller stepped in a Python loop against the Simulator as a plant = the Simulator's own run."""
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    ref = itasc.Simulator(task, seed=3, duration=2.0).run()
    plant = itasc.Simulator(task, seed=3, duration=2.0)
    ctrl = itasc.Controller(task)
    q_log, qdot_log = [], []
    while not plant.done:
        t = plant.time
        q, z = plant.measure()
        qdot, status = ctrl.step(t, q, z)
        plant.apply(qdot)
        q_log.append(q)
        qdot_log.append(qdot)
    assert same(np.array(q_log), ref["q"])
    assert same(np.array(qdot_log), ref["qdot"])
    est = ctrl.estimate
    assert same(est.mean, ref["est"][-1][[task.uncertainty_names.index(n) for n in est.names]])
    with pytest.raises(ValueError, match="plant"):
        plant.step()



def test_run_and_batch_release_the_gil(source):
    """While Simulator.run / batch work in a thread, this thread keeps running."""
    import threading
    import time

    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    for work in (lambda: itasc.Simulator(task, duration=8.0).run(), lambda: itasc.batch(task, runs=2, jobs=1, duration=4.0)):
        span = []

        def worker():
            t0 = time.perf_counter()
            work()
            span.append(time.perf_counter() - t0)

        th = threading.Thread(target=worker)
        stamps = []
        th.start()
        while th.is_alive():
            stamps.append(time.perf_counter())
            time.sleep(0.001)
        th.join()
        gaps = np.diff(stamps)
        # Holding the GIL, the worker would stop this loop for its whole run: one gap of about
        # the whole span. The median gap, not the largest, so that one preemption of this
        # thread on a loaded machine does not count as the GIL.
        assert len(stamps) > 10 and np.median(gaps) < 0.1 * span[0], (np.median(gaps), gaps.max(), span[0])
