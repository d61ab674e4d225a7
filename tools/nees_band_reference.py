#!/usr/bin/env python3
"""What the Monte-Carlo NEES criterion gives for an exact filter (docs/estimation.md).

The criterion of the estimation issue: over N seeded runs, the average NEES lies in its
two-sided 95% chi-square band at 90% or more of the cycles after 1 s. For a static parameter
the errors of a run are strongly correlated in time, so even a perfectly consistent filter
misses that often. This reproduces the statistic for the exact Kalman filter of a linear
Gaussian surrogate of fig3: a static 5-vector (prior sigma 1), two scalar readings per
1 ms cycle with slowly varying rows (periods 8 s and 4 s, like the Lissajous paths), noise
0.05 of the prior sigma, 16 s, N = 50 runs per batch; it prints the distribution of the
fraction of cycles in band over independent batches.

Usage: tools/nees_band_reference.py [BATCHES]   (Debian's python3-numpy; deterministic)
(200 batches take about 4 minutes.)
"""
import sys

import numpy as np

import chi2  # this directory's Wilson-Hilferty quantile

BATCHES = int(sys.argv[1]) if len(sys.argv) > 1 else 60
DT, T, N, DIM, SIGMA = 1e-3, 16.0, 50, 5, 0.05
Z975 = 1.959963984540054


lo, hi = chi2.quantile_z(-Z975, N * DIM) / N, chi2.quantile_z(Z975, N * DIM) / N
t = np.arange(int(T / DT)) * DT
rng = np.random.default_rng(0)
fractions = []
anees = []  # the batch's average NEES, averaged over the cycles after 1 s
for batch in range(BATCHES):
    x = rng.standard_normal((N, DIM))  # truth minus prior mean, per run
    info = np.eye(DIM)                 # information matrix (prior: identity)
    b = np.zeros((N, DIM))             # sum of h^T v / sigma^2 per run
    nees = []
    for tk in t:
        h = np.array([[1, np.sin(2 * np.pi * tk / 8), np.sin(2 * np.pi * tk / 4), 0, 0],
                      [0, 0, 0, 1, 0.3 + 0.2 * np.sin(2 * np.pi * tk / 8)]])
        v = SIGMA * rng.standard_normal((N, 2))
        info += h.T @ h / SIGMA**2
        b += (v @ h) / SIGMA**2
        if tk >= 1.0:
            err = (b - x) @ np.linalg.inv(info).T  # estimate minus truth of the exact filter
            nees.append(np.mean(np.einsum('ri,ij,rj->r', err, info, err)))
    nees = np.array(nees)
    fractions.append(np.mean((nees >= lo) & (nees <= hi)))
    anees.append(nees.mean())
fr = np.array(fractions)
print(f'band [{lo:.3f}, {hi:.3f}]; fraction of cycles in band over {BATCHES} batches of {N} runs:')
print(f'  quantiles 10% {np.quantile(fr, 0.1):.3f}, 25% {np.quantile(fr, 0.25):.3f}, median {np.median(fr):.3f}')
print(f'  P(fraction >= 0.9) = {np.mean(fr >= 0.9):.2f}, P(fraction <= 0.74) = {np.mean(fr <= 0.74):.2f}')
print(f'  quantiles 1% {np.quantile(fr, 0.01):.3f}, 2.5% {np.quantile(fr, 0.025):.3f}, 5% {np.quantile(fr, 0.05):.3f}')
an = np.array(anees)
print('average NEES over the cycles after 1 s: quantiles ' +
      ', '.join(f'{100 * p:g}% {np.quantile(an, p):.3f}' for p in (0.005, 0.025, 0.5, 0.975, 0.995)))
