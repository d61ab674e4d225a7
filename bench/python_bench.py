#!/usr/bin/env python3
"""Figures of the Python module (bench/README.md, "Python bindings"), never from timed tests.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py [--build build] [--repeat 5]

1. Overhead of one Controller.step from Python over the C++ step: the fig3 task's inputs of a
   whole run (t, q, z of Simulator(seed=7).run(), 16001 cycles) replayed into a fresh
   Controller, once from Python (each call timed with perf_counter_ns) and once in C++ in the
   same process (itasc._core._replay_steps: the same loop in C++, each Controller::step timed
   with steady_clock). Overhead = median of the Python calls - median of the C++ steps, per
   repetition; the figure is the median over repetitions.
2. The fig3 task (16 s at 1 kHz) stepped in a Python loop with the EKF: wall time of the loop
   of examples/python/control_loop.py (Simulator as the plant: measure, Controller.step, apply).
3. Simulator.run from Python (load_task, Simulator, run, the log into NumPy; without `out` no
   files are written, with `out=DIR` log.csv and summary.json too) against `itasc run` (the
   process: load, simulate, write log.csv and summary.json), wall and CPU time.
Repetitions interleave the contenders; medians are quoted (the machine is shared).
"""
import argparse
import json
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import itasc

ROOT = pathlib.Path(__file__).resolve().parents[1]
TASK = ROOT / "examples/fig3_plane_barrel_paper_ekf.yaml"


def cli_run(cli, out, seed=7):
    """Wall and CPU time (user + system of the child) of `itasc run`."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([cli, "run", str(TASK), "--out", str(out), "--seed", str(seed), "--quiet"], check=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def python_run(seed=7, out=None):
    """Wall and CPU time of load_task + Simulator + run (the log into NumPy), in this process;
    with `out`, log.csv and summary.json are written too, as `itasc run` does."""
    c0 = time.process_time()
    t0 = time.perf_counter()
    log = itasc.Simulator(itasc.load_task(str(TASK)), seed=seed, out=out).run()
    return time.perf_counter() - t0, time.process_time() - c0, log


def replay(task, t, q, z):
    """Per-call times (ns) of Controller.step from Python on a recorded input sequence (the
    inputs prepared beforehand: a float and two 1-D float64 arrays per cycle, as a loop reading
    sensors has them)."""
    ctrl = itasc.Controller(task)
    step = ctrl.step
    clock = time.perf_counter_ns
    ts, qs, zs = t.tolist(), list(q), list(z)
    out = np.empty(len(ts), dtype=np.int64)
    for k in range(len(ts)):
        tk, qk, zk = ts[k], qs[k], zs[k]
        t0 = clock()
        step(tk, qk, zk)
        out[k] = clock() - t0
    return out


def python_loop(task):
    ctrl = itasc.Controller(task)
    plant = itasc.Simulator(task)
    t0 = time.perf_counter()
    while not plant.done:
        t = plant.time
        q, z = plant.measure()
        qdot, status = ctrl.step(t, q, z)
        plant.apply(qdot)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description="Python binding figures")
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    cli = str(pathlib.Path(a.build) / "bin/itasc")
    task = itasc.load_task(str(TASK))

    overhead, py_median, cpp_median, loop_s, loop_cpu, run_py, run_cli, cpu_py, cpu_cli, run_files, cpu_files = (
        [] for _ in range(11))
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeat):
            out = pathlib.Path(tmp) / f"cli{r}"
            w, c = cli_run(cli, out)
            run_cli.append(w)
            cpu_cli.append(c)
            w, c, log = python_run()
            run_py.append(w)
            cpu_py.append(c)
            w, c, _ = python_run(out=str(pathlib.Path(tmp) / f"py{r}"))
            run_files.append(w)
            cpu_files.append(c)
            t = np.ascontiguousarray(log["t"])
            q = np.ascontiguousarray(log["q"])
            z = np.ascontiguousarray(log["z"])
            cpp = float(np.median(itasc._core._replay_steps(task, t, q, z))) / 1e3
            ns = replay(task, t, q, z)
            py = float(np.median(ns)) / 1e3
            py_median.append(py)
            cpp_median.append(cpp)
            overhead.append(py - cpp)
            c0 = time.process_time()
            loop_s.append(python_loop(task))
            loop_cpu.append(time.process_time() - c0)
            print(f"repetition {r + 1}: step from Python {py:.2f} us (C++ {cpp:.2f} us, overhead {py - cpp:.2f} us); "
                  f"Python loop {loop_s[-1]:.3f} s (CPU {loop_cpu[-1]:.3f} s); Simulator.run {run_py[-1]:.3f} s (CPU "
                  f"{cpu_py[-1]:.3f} s; with out=DIR {run_files[-1]:.3f} s, CPU {cpu_files[-1]:.3f} s), itasc run {run_cli[-1]:.3f} s "
                  f"(CPU {cpu_cli[-1]:.3f} s)",
                  flush=True)
    med = statistics.median
    res = {
        "load_average_at_end": os.getloadavg(),
        "python": sys.version.split()[0], "numpy": np.__version__, "repetitions": a.repeat,
        "step_python_median_us": med(py_median), "step_cpp_median_us": med(cpp_median),
        "step_overhead_median_us": med(overhead), "step_overhead_per_repetition_us": overhead,
        "fig3_python_loop_s": med(loop_s), "fig3_python_loop_per_repetition_s": loop_s,
        "fig3_python_loop_cpu_s": med(loop_cpu),
        "simulator_run_python_s": med(run_py), "itasc_run_s": med(run_cli),
        "simulator_run_ratio": med([p / c for p, c in zip(run_py, run_cli)]),
        "simulator_run_python_cpu_s": med(cpu_py), "itasc_run_cpu_s": med(cpu_cli),
        "simulator_run_cpu_ratio": med([p / c for p, c in zip(cpu_py, cpu_cli)]),
        "simulator_run_with_files_s": med(run_files), "simulator_run_with_files_cpu_s": med(cpu_files),
        "simulator_run_with_files_ratio": med([p / c for p, c in zip(run_files, run_cli)]),
        "simulator_run_with_files_cpu_ratio": med([p / c for p, c in zip(cpu_files, cpu_cli)]),
    }
    print(json.dumps(res, indent=2))
    ok = lambda b: "met" if b else "NOT met"
    print(f"step overhead {res['step_overhead_median_us']:.2f} us (goal <= 3 us: {ok(res['step_overhead_median_us'] <= 3)}); "
          f"fig3 Python loop {res['fig3_python_loop_s']:.3f} s (goal <= 0.5 s: {ok(res['fig3_python_loop_s'] <= 0.5)}); "
          f"Simulator.run / itasc run {res['simulator_run_ratio']:.3f} wall, {res['simulator_run_cpu_ratio']:.3f} CPU; "
          f"with out=DIR {res['simulator_run_with_files_ratio']:.3f} wall, {res['simulator_run_with_files_cpu_ratio']:.3f} "
          f"CPU (goal <= 1.10: {ok(max(res['simulator_run_ratio'], res['simulator_run_with_files_ratio']) <= 1.10)})")


if __name__ == "__main__":
    main()
