#!/usr/bin/env python3
"""The Monte-Carlo NEES statistic of `itasc batch` from the logs of single runs, with runs left out.

`itasc batch` averages the NEES of all its runs. To see what one run does to that average,
run the seeds one by one (`itasc run TASK --seed S --draw-initial-estimate --out DIR_S`
reproduces run S of a batch) and give this the run directories:

  tools/nees_of_runs.py [--without S]... DIR_1 DIR_2 ...   (Debian's python3-numpy)

Prints, for the cycles after 1 s, the fraction at which the average NEES lies in its two-sided
95% chi-square band (Wilson-Hilferty), the band, and the time average of the average NEES.
A directory's seed is read from its summary.json.
"""
import argparse
import csv
import json
import os
from statistics import NormalDist

import numpy as np

import chi2  # this directory's Wilson-Hilferty quantile

ap = argparse.ArgumentParser()
ap.add_argument('--without', type=int, action='append', default=[], metavar='S')
ap.add_argument('dirs', nargs='+')
a = ap.parse_args()
rows, dim = [], None
for d in a.dirs:
    summary = json.load(open(os.path.join(d, 'summary.json')))
    if summary['seed'] in a.without:
        continue
    dim = summary['nees']['dimension']
    with open(os.path.join(d, 'log.csv')) as f:
        log = list(csv.DictReader(f))
    dt = summary['dt_s']
    rows.append([float(r['nees']) for r in log][int(round(1.0 / dt)):])
n = len(rows)
nees = np.array(rows).mean(axis=0)
k, z = dim * n, NormalDist().inv_cdf(0.975)
lo, hi = (chi2.quantile_z(s * z, k) / n for s in (-1, 1))
print(f'{n} runs: average NEES in [{lo:.2f}, {hi:.2f}] at {100 * np.mean((nees >= lo) & (nees <= hi)):.1f}% '
      f'of the cycles after 1 s; its time average {nees.mean():.2f} (dimension {dim})')
