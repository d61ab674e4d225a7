"""Chi-square quantiles by the Wilson-Hilferty approximation, for the tools' NEES bands.

    quantile_z(z, k) = k (1 - 2/(9k) + z sqrt(2/(9k)))^3, z the standard normal quantile;
    quantile(p, k)   = quantile_z(Phi^-1(p), k).

Relative error about 0.2% at k = 5 (the 50% and 99% quantiles: 4.363 against 4.351, 15.117
against 15.086) and about 1e-4 at k = 250. Standard library only.
"""
from statistics import NormalDist


def quantile_z(z, k):
    """The chi-square(k) quantile at the standard normal quantile z."""
    return k * (1 - 2 / (9 * k) + z * (2 / (9 * k)) ** 0.5) ** 3


def quantile(p, k):
    """The p quantile of chi-square with k degrees of freedom."""
    return quantile_z(NormalDist().inv_cdf(p), k)
