#!/usr/bin/env python3
"""The NEES of many runs over time, one band per configuration: is the filter honest, and when?

Usage:  /usr/bin/python3 tools/nees_over_runs_plot.py --out PNG LABEL=DIR [LABEL=DIR ...]

Each DIR holds one sub-directory per run, as `itasc run TASK --seed S --draw-initial-estimate
--log-rate R --out DIR/S` writes it (log.csv with the columns t and nees, summary.json). For each
configuration the figure shows, against time, the median over runs of the NEES (solid) and its
10-90% band over runs (shaded), on a log scale, with the chi-square quantiles of the state's
dimension: the 50% (dashed) and the 99% (dotted; a run whose own median after 1 s lies above it
is counted "overconfident", as `itasc study` counts it). The legend gives the number of runs and
that fraction. The runs of one configuration must share their times (the same task, duration and
log rate). Debian's python3-numpy and python3-matplotlib (Agg) only.
"""
import argparse
import csv
import json
import os
import sys
import numpy as np
import matplotlib

from chi2 import quantile as chi2_quantile  # this directory's Wilson-Hilferty quantile

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(directory):
    times, runs, dim = None, [], None
    for name in sorted(os.listdir(directory)):
        run = os.path.join(directory, name)
        if not os.path.isfile(os.path.join(run, "log.csv")):
            continue
        with open(os.path.join(run, "summary.json"), encoding="utf-8") as f:
            d = json.load(f)["nees"]["dimension"]
        if dim is not None and d != dim:
            sys.exit(f"nees_over_runs_plot: {run}: NEES dimension {d}, the others' {dim}")
        dim = d
        t, nees = [], []
        with open(os.path.join(run, "log.csv"), encoding="utf-8") as f:
            for row in csv.DictReader(f):
                t.append(float(row["t"]))
                nees.append(float(row["nees"]))
        if times is None:
            times = np.array(t)
        elif len(t) != len(times) or not np.allclose(t, times):
            sys.exit(f"nees_over_runs_plot: {run}: its times differ from the first run's")
        runs.append(nees)
    if not runs:
        sys.exit(f"nees_over_runs_plot: {directory}: no run directory with a log.csv")
    return times, np.array(runs), dim


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="NEES over runs")
    ap.add_argument("configs", nargs="+", metavar="LABEL=DIR")
    a = ap.parse_args()
    fig, ax = plt.subplots(figsize=(7.2, 4.4), dpi=110)
    dim = None
    for i, spec in enumerate(a.configs):
        label, _, directory = spec.partition("=")
        if not directory:
            sys.exit(f"nees_over_runs_plot: '{spec}' is not LABEL=DIR")
        t, nees, dim = load(directory)
        colour = f"C{i % 10}"
        lo, med, hi = np.percentile(nees, [10, 50, 90], axis=0)
        after = t > 1.0
        run_medians = np.median(nees[:, after], axis=1)
        over = np.mean(run_medians > chi2_quantile(0.99, dim))
        ax.fill_between(t, lo, hi, color=colour, alpha=0.2, linewidth=0)
        ax.plot(t, med, color=colour, label=f"{label}: median, 10-90% ({len(nees)} runs; "
                                            f"{100 * over:.1f}% overconfident)")
    ax.axhline(chi2_quantile(0.5, dim), color="k", ls="--", lw=0.8, label=f"chi2({dim}) median")
    ax.axhline(chi2_quantile(0.99, dim), color="k", ls=":", lw=0.8, label=f"chi2({dim}) 99%")
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"NEES (dimension {dim})")
    ax.set_title(a.title)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out)
    print(a.out)


if __name__ == "__main__":
    main()
