#!/usr/bin/env python3
"""A run as a real robot would log it: no truth. Copies RUN to OUT without the columns that a
simulator alone knows: log.csv's true_*, spot_*, spotsurf_*, nees; view_frames.csv's true_* and
dspot_* (the desired spots on the true surfaces). Usage: strip_truth.py RUN OUT"""
import os
import shutil
import sys

run, out = sys.argv[1:3]
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
drop = {"log.csv": ("true_", "spot_", "spotsurf_", "nees"), "view_frames.csv": ("true_", "dspot_")}
for name in ("log.csv", "view_frames.csv"):
    with open(os.path.join(run, name)) as f, open(os.path.join(out, name), "w") as g:
        header = f.readline().rstrip("\n").split(",")
        keep = [i for i, h in enumerate(header) if not h.startswith(drop[name])]
        g.write(",".join(header[i] for i in keep) + "\n")
        for line in f:
            v = line.rstrip("\n").split(",")
            g.write(",".join(v[i] for i in keep) + "\n")
shutil.copy(os.path.join(run, "view_scene.json"), out)
