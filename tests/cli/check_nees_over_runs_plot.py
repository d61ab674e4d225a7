#!/usr/bin/env python3
"""CTest of tools/nees_over_runs_plot.py: its figure from two small sets of runs, and bad input.

Usage: check_nees_over_runs_plot.py PYTHON ITASC SOURCE_DIR WORK_DIR

Runs fig3 (1.5 s, 100 log rows per s) for seeds 1 and 2 with the estimate drawn from the prior,
twice (the shipped file, and the paper's EKF file), and draws the figure: exit 0, the PNG named
on stdout exists and is not empty. Then bad input: a configuration without LABEL=, a directory
without runs, and runs whose times differ from the first run's: a non-zero exit and a message.
"""

import os
import shutil
import sys

from check_study import fail, run  # this directory's helpers: run a command, fail with a message


def main(python, itasc, src, work):
    shutil.rmtree(work, ignore_errors=True)
    tool = os.path.join(src, "tools/nees_over_runs_plot.py")
    dirs = {}
    for name, task, duration in (("shipped", "fig3_plane_barrel.yaml", "1.5"), ("ekf", "fig3_plane_barrel_paper_ekf.yaml", "1.5"),
                                 ("short", "fig3_plane_barrel.yaml", "1.2")):
        dirs[name] = os.path.join(work, name)
        for seed in ("1", "2") if name != "short" else ("1",):
            rc, text = run([itasc, "run", os.path.join(src, "examples", task), "--seed", seed, "--draw-initial-estimate",
                            "--duration", duration, "--log-rate", "100", "--quiet", "--allow-failures",
                            "--out", os.path.join(dirs[name], seed)])
            if rc != 0:
                fail(f"itasc run {task} --seed {seed}: exit {rc}\n{text}")
    png = os.path.join(work, "nees.png")
    rc, text = run([python, tool, "--out", png, f"smoother={dirs['shipped']}", f"ekf={dirs['ekf']}"])
    print(text)
    if rc != 0 or text.strip() != png or not os.path.isfile(png) or os.path.getsize(png) < 1000:
        fail(f"the figure: exit {rc}, output {text!r}")
    # Bad input.
    mixed = os.path.join(work, "mixed")
    shutil.copytree(dirs["shipped"], mixed)
    shutil.copytree(os.path.join(dirs["short"], "1"), os.path.join(mixed, "3"))
    empty = os.path.join(work, "empty")
    os.makedirs(empty)
    for args, says in (([dirs["shipped"]], "is not LABEL=DIR"), ([f"none={empty}"], "no run directory"),
                       ([f"mixed={mixed}"], "times differ")):
        rc, text = run([python, tool, "--out", os.path.join(work, "bad.png")] + args)
        if rc == 0 or says not in text:
            fail(f"{args}: exit {rc}, expected a message with {says!r}, got {text!r}")
    if os.path.exists(os.path.join(work, "bad.png")):
        fail("a figure was written from bad input")
    print("ok")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(*sys.argv[1:])
