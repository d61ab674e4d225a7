#!/usr/bin/env python3
"""Behaviour unchanged? Runs every shipped example (examples/*.yaml) with two builds of the
`itasc` tool and compares their log.csv column by column.

A refactoring must not change results: every numeric cell of the new log must equal the
reference's to |new - ref| <= tol * max(1, |ref|) (default tol 1e-9), empty cells must stay
empty, and both logs must have the same columns and rows. Each example runs with its file's
own seed (or --seed). Exit 0 when every example matches, 1 otherwise, 2 on a usage error.

usage:
  # the reference: the commit before the change, built once (only the tool is needed)
  git worktree add /tmp/itasc-ref 1b322e8
  cmake -S /tmp/itasc-ref -B /tmp/itasc-ref/build -DCMAKE_BUILD_TYPE=Release \\
        -DITASC_BUILD_TESTS=OFF -DITASC_BUILD_BENCHMARKS=OFF -DITASC_BUILD_EXAMPLES=OFF
  cmake --build /tmp/itasc-ref/build -j2 --target itasc_cli
  tools/compare_example_logs.py --ref /tmp/itasc-ref/build/bin/itasc --new build/bin/itasc
"""
import argparse
import csv
import glob
import math
import os
import subprocess
import sys
import tempfile


def run(tool, task, out, seed):
    cmd = [tool, "run", task, "--out", out, "--quiet"]
    if seed is not None:
        cmd += ["--seed", str(seed)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
    with open(os.path.join(out, "log.csv"), newline="") as f:
        return list(csv.reader(f))


def compare(ref, new, tol):
    """Returns (worst relative difference, its column, its row, list of structural problems)."""
    problems = []
    # Columns the new build adds (at any place) are left out; a column it lost is a problem.
    lost = [c for c in ref[0] if c not in new[0]]
    if lost:
        problems.append(f"columns lost: {lost}")
        return 0.0, "", 0, problems
    idx = [new[0].index(c) for c in ref[0]]
    new = [[row[k] if k < len(row) else "" for k in idx] for row in new]
    if len(ref) != len(new):
        problems.append(f"rows: reference {len(ref) - 1}, new {len(new) - 1}")
    worst, where, at = 0.0, "", 0
    for i, (a, b) in enumerate(zip(ref[1:], new[1:]), start=1):  # new: in ref's column order
        for name, x, y in zip(ref[0], a, b):
            if x == y:
                continue
            if x == y:  # equal text (numbers or a feature's state)
                continue
            if (x == "") != (y == ""):
                problems.append(f"row {i} column {name}: '{x}' vs '{y}'")
                continue
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                problems.append(f"row {i} column {name}: '{x}' vs '{y}'")
                continue
            if math.isnan(fx) and math.isnan(fy):
                continue
            d = abs(fx - fy) / max(1.0, abs(fx))
            if not d <= worst:
                worst, where, at = d, name, i
    return worst, where, at, problems[:10]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", required=True, help="the reference build's itasc tool")
    ap.add_argument("--new", required=True, help="the itasc tool under test")
    ap.add_argument("--examples", default=os.path.join(os.path.dirname(__file__), "..", "examples"))
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--seed", type=int, default=None, help="override every example's seed")
    a = ap.parse_args()
    tasks = sorted(glob.glob(os.path.join(a.examples, "*.yaml")))
    if not tasks:
        print(f"compare_example_logs: no examples in {a.examples}", file=sys.stderr)
        return 2
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for task in tasks:
            name = os.path.splitext(os.path.basename(task))[0]
            try:
                ref = run(a.ref, task, os.path.join(tmp, "ref", name), a.seed)
                new = run(a.new, task, os.path.join(tmp, "new", name), a.seed)
            except RuntimeError as e:
                print(f"{name}: FAILED to run: {e}")
                failed += 1
                continue
            worst, where, at, problems = compare(ref, new, a.tol)
            ok = not problems and worst <= a.tol
            failed += not ok
            print(f"{name:32s} {'ok  ' if ok else 'DIFF'} rows {len(new) - 1:6d} cols {len(new[0]):3d} "
                  f"max rel diff {worst:.2e}" + (f" ({where}, row {at})" if worst > 0 else ""))
            for p in problems:
                print(f"    {p}")
    print(f"{len(tasks) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
