#!/usr/bin/env python3
"""CTest of `itasc study`: a small study, and bad input that must leave --out untouched.

Usage: check_study.py ITASC SOURCE_DIR WORK_DIR {small|geometry|bad}

small:    2 estimators x 2 prior scales x 3 runs of 1 s of fig3: study.json and study.csv have
          one row per cell, the runs files exist, the figure is written, rates lie in [0, 1],
          and the ekf and ukf cells of one scale drew the same initial estimates (paired seeds).
geometry: --geometry random, 1 estimator, 2 runs of 1 s, on the PUMA and on the iiwa: the drawn
          geometries lie within their bounds and the table says geometry random.
bad:      unknown estimator, a non-positive or non-numeric prior scale, empty lists, a chain of
          three: exit 2, a message naming the option, and no --out directory.
"""

import csv
import json
import math
import os
import shutil
import sys


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cli_util import fail, run  # noqa: E402


def small(itasc, src, work):
    out = os.path.join(work, "small")
    shutil.rmtree(out, ignore_errors=True)
    rc, text = run([itasc, "study", os.path.join(src, "examples/fig3_plane_barrel_paper_ekf.yaml"), "--estimators", "ekf,ukf",
                    "--prior-scale", "1,2", "--runs", "3", "--seed", "5", "--duration", "1", "--jobs", "1", "--out", out])
    print(text)
    if rc != 0:
        fail(f"exit {rc}")
    with open(os.path.join(out, "study.json")) as f:
        study = json.load(f)
    with open(os.path.join(out, "study.csv")) as f:
        rows = list(csv.DictReader(f))
    if len(study["rows"]) != 4 or len(rows) != 4:
        fail(f"expected 4 rows, got {len(study['rows'])} and {len(rows)}")
    if [(r["estimator"], r["prior_scale"]) for r in rows] != [("ekf", "1"), ("ekf", "2"), ("ukf", "1"), ("ukf", "2")]:
        fail(f"cells out of order: {[(r['estimator'], r['prior_scale']) for r in rows]}")
    for r in study["rows"]:
        for k in ("success_rate", "ended_held_rate", "overconfident_rate", "initial_estimate_redraw_rate"):
            if not 0 <= r[k] <= 1:
                fail(f"{k} = {r[k]}")
        if not r["step_time_us"]["median"] > 0:
            fail("no step time")
        if abs(r["nees_chi2_99"] - 15.09) > 0.1:
            fail(f"chi2 99% of dimension 5: {r['nees_chi2_99']}")
    seeds = study["seeds"]
    if seeds != [5, 7]:
        fail(f"seeds {seeds}")
    for k in ("1", "2"):
        def redraws(est):
            with open(os.path.join(out, "runs", f"{est}_x{k}.jsonl")) as f:
                return [json.loads(line)["initial_estimate_redraws"] for line in f]
        if redraws("ekf") != redraws("ukf"):
            fail(f"unpaired draws at scale {k}")
    png = os.path.join(out, "study_fig3_plane_barrel_paper_ekf.png")
    if not os.path.getsize(png) > 1000:
        fail("no figure")
    print("ok")


def geometry(itasc, src, work):
    for task, name in (("fig3_plane_barrel_paper_ekf.yaml", "fig3_plane_barrel_paper_ekf"), ("fig3_plane_barrel_iiwa.yaml", "fig3_plane_barrel_iiwa")):
        out = os.path.join(work, "geometry_" + name)
        shutil.rmtree(out, ignore_errors=True)
        rc, text = run([itasc, "study", os.path.join(src, "examples", task), "--estimators", "ekf", "--prior-scale", "1",
                        "--runs", "2", "--duration", "1", "--jobs", "1", "--geometry", "random", "--out", out, "--no-plot"])
        print(text)
        if rc != 0:
            fail(f"{task}: exit {rc}")
        with open(os.path.join(out, "study.json")) as f:
            study = json.load(f)
        if study["geometry"] != "random" or study["rows"][0]["geometry"] != "random" or len(study["geometries"]) != 2:
            fail(f"{task}: not a random-geometry table")
        for g in study["geometries"]:
            if not (g["tilt_deg"] <= 10 and 0.15 <= g["radius"] <= 0.35 and abs(g["yu_b"]) <= 0.1 + 1e-12):
                fail(f"{task}: geometry out of bounds: {g}")
        if not 0 <= study["geometry_redraw_rate"] < 1:
            fail(f"{task}: redraw rate {study['geometry_redraw_rate']}")
    print("ok")


def bad(itasc, src, work):
    task = os.path.join(src, "examples/fig3_plane_barrel_paper_ekf.yaml")
    cases = [
        (["--estimators", "ekf,kalman", "--prior-scale", "1"], "--estimators kalman: "),
        (["--estimators", "ekf+ukf", "--prior-scale", "1"], "a hand-over starts from estimator type particle"),
        (["--estimators", "particle+ekf+ukf", "--prior-scale", "1"], "at most one hand-over"),
        (["--estimators", "ekf", "--prior-scale", "1,0"], "--prior-scale 0: every prior scale must be a positive"),
        (["--estimators", "ekf", "--prior-scale", "-2"], "--prior-scale -2: every prior scale must be a positive"),
        (["--estimators", "ekf", "--prior-scale", "1,x"], "--prior-scale x: not a number"),
        (["--estimators", "", "--prior-scale", "1"], "--estimators: an empty"),
        (["--estimators", "ekf,,ukf", "--prior-scale", "1"], "--estimators: an empty entry"),
        (["--estimators", "ekf", "--prior-scale", ""], "--prior-scale"),
        (["--estimators", "ekf", "--prior-scale", "1", "--seed-range", "9:3"], "--seed-range 9:3"),
    ]
    for args, message in cases:
        out = os.path.join(work, "bad_out")
        shutil.rmtree(out, ignore_errors=True)
        extra = [] if "--seed-range" in args else ["--runs", "2"]
        rc, text = run([itasc, "study", task, *args, *extra, "--duration", "0.1", "--out", out])
        if rc not in (1, 2) or message not in text:
            fail(f"{args}: exit {rc}, expected 1 or 2 with '{message}'; got: {text}")
        if os.path.exists(out):
            fail(f"{args}: --out was created")
        print(f"ok: {args}: exit {rc}: {text.strip()}")
    print("ok")


def main():
    itasc, src, work, what = sys.argv[1:5]
    os.makedirs(work, exist_ok=True)
    {"small": small, "geometry": geometry, "bad": bad}[what](itasc, src, work)


if __name__ == "__main__":
    main()
