#!/usr/bin/env python3
"""Checks a run's log.csv against the joint bounds of the velocity solver: every joint position
within its URDF limits and every joint velocity within its velocity limit (times the factor)
at every cycle; after --after seconds, the constraints named in --served tracked to --max-error
in every cycle at task scale 1 whose last --settle seconds were unscaled too; with
--require-scaled, some cycle scaled (task_scale < 1) and every scaled cycle reported degraded.

usage: check_bounds.py DIR --urdf FILE [--velocity-factor F] [--after S] [--served a,b]
                       [--max-error E] [--settle S] [--require-scaled]
"""
import argparse
import csv
import sys
import xml.etree.ElementTree as ET


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--velocity-factor", type=float, default=1.0)
    ap.add_argument("--after", type=float, default=1.0)
    ap.add_argument("--served", default="")
    ap.add_argument("--max-error", type=float, default=1e-4)
    ap.add_argument("--settle", type=float, default=0.5)
    ap.add_argument("--require-scaled", action="store_true")
    a = ap.parse_args()
    limits = {}
    for j in ET.parse(a.urdf).getroot().iter("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "prismatic") and lim is not None:
            limits[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")), float(lim.get("velocity")))
    with open(a.dir + "/log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ok = True
    for name, (lo, hi, v) in limits.items():
        if "q_" + name not in rows[0]:
            continue
        q = [float(r["q_" + name]) for r in rows]
        qd = [abs(float(r["qdot_" + name])) for r in rows]
        vmax = v * a.velocity_factor
        fine = min(q) >= lo - 1e-12 and max(q) <= hi + 1e-12 and max(qd) <= vmax * (1 + 1e-9)
        print("%-8s q in [%.4f, %.4f] (limits [%.4f, %.4f]), |qdot| <= %.4f (limit %.4f): %s"
              % (name, min(q), max(q), lo, hi, max(qd), vmax, "ok" if fine else "FAIL"))
        ok = ok and fine
    scale = [float(r["task_scale"]) for r in rows]
    t = [float(r["t"]) for r in rows]
    saturated = sum(1 for r in rows if float(r["saturated"]) > 0)
    scaled = [i for i, s in enumerate(scale) if s < 1]
    print("cycles with a joint at a bound: %d of %d; scaled: %d (smallest scale %.3f)"
          % (saturated, len(rows), len(scaled), min(scale)))
    if a.require_scaled:
        if not scaled:
            print("no cycle scaled: FAIL")
            ok = False
        bad = [i for i in scaled if rows[i]["health"] != "1"]
        if bad:
            print("%d scaled cycles not reported degraded: FAIL" % len(bad))
            ok = False
    last_scaled = -1e300
    for c in [c for c in a.served.split(",") if c]:
        worst, n = 0.0, 0
        last_scaled = -1e300
        for i, r in enumerate(rows):
            if scale[i] < 1:
                last_scaled = t[i]
                continue
            if t[i] < a.after or t[i] - last_scaled < a.settle:
                continue
            worst = max(worst, abs(float(r["yd_" + c]) - float(r["y_" + c])))
            n += 1
        fine = worst <= a.max_error
        print("%-8s |y_d - y| <= %.3g over %d unscaled cycles (bound %.3g): %s"
              % (c, worst, n, a.max_error, "ok" if fine else "FAIL"))
        ok = ok and fine
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
