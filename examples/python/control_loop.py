#!/usr/bin/env python3
"""A Controller stepped in a plain Python loop: the shape of code that drives a real robot.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/control_loop.py [--duration 16]

Here the robot, the plane, the barrel and the lasers are the simulator (itasc.Simulator as a
plant: measure() reads the encoders and lasers, apply() moves the world on by dt). On a real
robot the two marked lines are where the hardware goes; everything else stays as it is.
"""
import argparse
import pathlib
import time

import numpy as np

import itasc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default=str(ROOT / "examples/fig3_plane_barrel.yaml"))
    ap.add_argument("--duration", type=float, default=None, help="s (default: the task's)")
    a = ap.parse_args()

    task = itasc.load_task(a.task)
    ctrl = itasc.Controller(task)  # configuration: allocates everything, closes the loops at q0
    plant = itasc.Simulator(task, duration=a.duration)  # stands in for the robot and the world
    dt = plant.dt
    held = 0
    wall = time.perf_counter()
    while not plant.done:
        t = plant.time  # on a real robot: the time of this cycle's sample (s)

        # --- hardware: read the joint encoders (rad) and the laser distances (m) here ---
        q, z = plant.measure()

        qdot, status = ctrl.step(t, q, z)
        if status.health == "failed":  # no usable command: qdot is zero, hold the robot
            held += 1

        # --- hardware: send the joint velocity command qdot (rad/s) to the drives here ---
        plant.apply(qdot)

        if plant.cycle % round(2.0 / dt) == 0:  # every 2 s: where the estimate stands
            e = ctrl.estimate
            print(f"t = {t:5.2f} s  " + "  ".join(f"{n} {m: .4f}" for n, m in zip(e.names, e.mean)))

    wall = time.perf_counter() - wall
    e = ctrl.estimate
    true = plant.true_uncertainty[[task.uncertainty_names.index(n) for n in e.names]]
    print(f"control_loop.py: {plant.cycles} cycles in {wall:.2f} s of wall time ({1e6 * wall / plant.cycles:.1f} us per "
          f"cycle, plant included), held {held} cycles")
    print("final error (estimate - true): " + "  ".join(f"{n} {d: .2e}" for n, d in zip(e.names, e.mean - true)))
    print(f"max |error| / sigma: {np.max(np.abs(e.mean - true) / e.sigma):.2f}")


if __name__ == "__main__":
    main()
