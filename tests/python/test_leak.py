"""No leak: 1e5 Controller.step calls from Python (no log kept) leave the resident memory flat."""
import os

import itasc


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_controller_step_does_not_leak(source):
    task = itasc.load_task(str(source / "examples/fig3_plane_barrel_paper_ekf.yaml"))
    plant = itasc.Simulator(task, seed=2, duration=115.0)  # a plant for 115 001 cycles
    ctrl = itasc.Controller(task)
    health = {}

    def cycles(count):
        for _ in range(count):
            t = plant.time
            q, z = plant.measure()
            qdot, status = ctrl.step(t, q, z)
            plant.apply(qdot)
            h = status.health
            health[h] = health.get(h, 0) + 1

    cycles(10_000)  # warm-up
    before = rss_bytes()
    cycles(100_000)
    after = rss_bytes()
    assert after - before <= 1 << 20, f"resident memory grew by {(after - before) / 1024:.0f} KiB over 1e5 steps"
    assert health.get("failed", 0) == 0, health  # the loop really controlled the robot
