#!/usr/bin/env python3
"""The figure of an `itasc study`: success rate against prior scale, one line per estimator.

Usage:  /usr/bin/python3 tools/itasc_study_plot.py DIR

Reads DIR/study.json and writes DIR/study_<task name>.png (printing its path): success rate
(solid, with its 95% Wilson score interval as an error bar: n runs per point cannot tell
rates closer than that) and runs ended held (dotted, same colour) against the prior scale K,
one line per estimator configuration; the title names the task, the geometry and the number of runs per
point. Only matplotlib (Agg) is used. Exit status: 0 on success, 2 when study.json is missing
or unreadable.
"""

import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def wilson(rate, n, z=1.959964):
    """The 95% Wilson score interval of a binomial rate from n trials, as (lower, upper)."""
    if n <= 0:
        return rate, rate
    d = 1 + z * z / n
    centre = (rate + z * z / (2 * n)) / d
    half = z * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / d
    return centre - half, centre + half


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = os.path.join(argv[1], "study.json")
    try:
        with open(path, encoding="utf-8") as f:
            study = json.load(f)
    except (OSError, ValueError) as e:
        print(f"itasc_study_plot: {path}: {e}", file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for i, name in enumerate(study["estimators"]):
        rows = sorted((r for r in study["rows"] if r["estimator"] == name), key=lambda r: r["prior_scale"])
        k = [r["prior_scale"] for r in rows]
        colour = f"C{i % 10}"
        rate = [r["success_rate"] for r in rows]
        ci = [wilson(p, r.get("runs", study["runs"])) for p, r in zip(rate, rows)]
        # At a rate of 0 or 1 the interval's end equals the rate up to rounding: clip at 0.
        ax.errorbar(k, [100 * p for p in rate], yerr=[[max(0.0, 100 * (p - lo)) for p, (lo, _) in zip(rate, ci)],
                                                      [max(0.0, 100 * (hi - p)) for p, (_, hi) in zip(rate, ci)]],
                    fmt="o-", color=colour, capsize=3, label=f"{name}: success (95% interval)")
        ax.plot(k, [100 * r["ended_held_rate"] for r in rows], "x:", color=colour, label=f"{name}: ended held")
    ax.set_xlabel("prior scale K (initial estimate drawn from N(truth, (K sigma)^2))")
    ax.set_ylabel("% of runs")
    ax.set_ylim(-3, 103)
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{study['task_name']}: geometry {study['geometry']}, {study['runs']} runs per point "
                 f"(seeds {study['seeds'][0]}..{study['seeds'][1]})", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    out = os.path.join(argv[1], f"study_{study['task_name']}.png")
    fig.savefig(out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
