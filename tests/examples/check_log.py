#!/usr/bin/env python3
"""Checks a run's log.csv for the hardening expectations: every cycle logged, no NaN or
empty value except where a value may be absent (laser readings z_, true spots spot_ and
spotsurf_ when the beam misses, nees without estimation), commands within the joint limits.

usage: check_log.py DIR --rows N --urdf FILE [--require-nees]
"""
import argparse
import csv
import math
import sys
import xml.etree.ElementTree as ET


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--rows", type=int, required=True)
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--require-nees", action="store_true")
    a = ap.parse_args()
    limits = {}
    for j in ET.parse(a.urdf).getroot().iter("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "prismatic") and lim is not None:
            limits[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")), float(lim.get("velocity")))
    with open(a.dir + "/log.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ok = True
    if len(rows) != a.rows:
        print("rows: %d, expected %d: FAIL" % (len(rows), a.rows))
        ok = False
    optional = ("z_", "spot_", "spotsurf_") + (() if a.require_nees else ("nees",))
    bad = 0
    for r in rows:
        for k, v in r.items():
            if k.startswith("health_"):  # a feature's state: ok, degraded, dropped, re-acquiring, held
                if v not in ("ok", "degraded", "dropped", "re-acquiring", "held"):
                    bad += 1
                continue
            if v == "":
                if not k.startswith(optional):
                    bad += 1
                continue
            if not math.isfinite(float(v)):
                bad += 1
    print("non-finite or missing values where a value is required: %d %s" % (bad, "ok" if bad == 0 else "FAIL"))
    ok &= bad == 0
    worst_v, worst_q = 0.0, 0.0
    for r in rows:
        for name, (lo, hi, vmax) in limits.items():
            if "qdot_" + name not in r:
                continue
            worst_v = max(worst_v, abs(float(r["qdot_" + name])) / vmax)
            q = float(r["q_" + name])
            worst_q = max(worst_q, (lo - q) if q < lo else (q - hi) if q > hi else 0.0)
    print("largest |qdot| / velocity limit: %.4f %s" % (worst_v, "ok" if worst_v <= 1 + 1e-9 else "FAIL"))
    print("largest excursion beyond a position limit: %.3g rad %s" % (worst_q, "ok" if worst_q <= 1e-9 else "FAIL"))
    ok &= worst_v <= 1 + 1e-9 and worst_q <= 1e-9
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
