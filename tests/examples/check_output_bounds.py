#!/usr/bin/env python3
"""Checks a run's log.csv against an output's bounds (docs/task-file.md "Bounds"): the output
y_<name> stays within [--lower - --tol, --upper + --tol] in every cycle; with --require-active,
some cycle has the inequality at a bound (bounds_active > 0), so that the bound mattered; after
--after seconds, the constraints named in --served (those above the levels the bound may
scale) tracked to --max-error in every cycle.

usage: check_output_bounds.py DIR --output NAME --lower LO --upper HI [--tol T]
                              [--require-active] [--after S] [--served a,b] [--max-error E]
"""
import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--output", required=True, help="the column y_<output> of log.csv")
    ap.add_argument("--lower", type=float, required=True)
    ap.add_argument("--upper", type=float, required=True)
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--require-active", action="store_true")
    ap.add_argument("--after", type=float, default=1.0)
    ap.add_argument("--served", default="")
    ap.add_argument("--max-error", type=float, default=1e-4)
    a = ap.parse_args()
    with open(a.dir + "/log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ok = True
    y = [float(r["y_" + a.output]) for r in rows]
    lo, hi = min(y), max(y)
    fine = lo >= a.lower - a.tol and hi <= a.upper + a.tol
    print("%s in [%.6f, %.6f] (bounds [%.6f, %.6f], tolerance %.2g): %s"
          % (a.output, lo, hi, a.lower, a.upper, a.tol, "ok" if fine else "FAIL"))
    ok = ok and fine
    active = sum(1 for r in rows if float(r["bounds_active"]) > 0)
    scale = [float(r["task_scale"]) for r in rows]
    print("cycles with an inequality at a bound: %d of %d; scaled: %d"
          % (active, len(rows), sum(1 for s in scale if s < 1)))
    if a.require_active and active == 0:
        print("the bound was never active: FAIL")
        ok = False
    for c in [c for c in a.served.split(",") if c]:
        worst, n = 0.0, 0
        for i, r in enumerate(rows):
            if float(r["t"]) < a.after:
                continue
            worst = max(worst, abs(float(r["yd_" + c]) - float(r["y_" + c])))
            n += 1
        fine = n > 0 and worst <= a.max_error
        print("%-8s |y_d - y| <= %.3g over %d cycles (bound %.3g): %s"
              % (c, worst, n, a.max_error, "ok" if fine else "FAIL"))
        ok = ok and fine
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
