"""Is the filter honest about its uncertainty? The normalised estimation error squared.

For a consistent filter the error e = x_true - x_est (angle wrapped) is zero-mean with
covariance P, so at every step

    NEES = e^T P^-1 e   ~   chi-square with 3 degrees of freedom,

and lies inside [chi2_3(a/2), chi2_3(1 - a/2)] for a share 1 - a of the steps. Far above
the band the filter is overconfident (P too small: Q or R too small); far below,
it is too cautious (P too large).
"""

from __future__ import annotations

import functools

import numpy as np

from .._validate import finite_float, integer_at_least, probability_float
from ..errors import ConfigError
from ..frames import wrap_angle

__all__ = ["chi2_quantile", "chi2_bounds", "nees", "share_inside"]


def chi2_quantile(probability: float, dof: int) -> float:
    """The value below which a chi-square variable with ``dof`` degrees of freedom falls with ``probability``."""
    return _chi2_quantile(probability_float("probability", probability), integer_at_least("dof", dof, 1))


@functools.lru_cache(maxsize=64)
def _chi2_quantile(p: float, dof: int) -> float:
    # kept: every filter made (a tuning panel makes one per change) asks for the same gate
    from scipy.stats import chi2

    return float(chi2.ppf(p, dof))


def chi2_bounds(dof: int = 3, probability: float = 0.95) -> tuple[float, float]:
    """The two-sided band (lower, upper) holding ``probability`` of a chi-square(dof) variable."""
    tail = 0.5 * (1.0 - finite_float("probability", probability))
    return chi2_quantile(tail, dof), chi2_quantile(1.0 - tail, dof)


def nees(truth, estimates, covariances) -> np.ndarray:
    """(n,) NEES e^T P^-1 e per step from ``truth`` and ``estimates`` (n, 3) and ``covariances`` (n, 3, 3)."""
    truth = np.asarray(truth, dtype=float).reshape(-1, 3)
    estimates = np.asarray(estimates, dtype=float).reshape(-1, 3)
    covariances = np.asarray(covariances, dtype=float).reshape(-1, 3, 3)
    if not truth.shape[0] == estimates.shape[0] == covariances.shape[0]:
        raise ConfigError(
            f"truth, estimates and covariances must have one row per step, got {truth.shape[0]}, "
            f"{estimates.shape[0]} and {covariances.shape[0]} rows"
        )
    e = truth - estimates
    e[:, 2] = wrap_angle(e[:, 2])
    # e^T P^-1 e, solved rather than inverted
    return np.einsum("ni,ni->n", e, np.linalg.solve(covariances, e[..., None])[..., 0])


def share_inside(values, bounds: tuple[float, float]) -> float:
    """The share of ``values`` inside the closed band ``bounds`` = (lower, upper)."""
    values = np.asarray(values, dtype=float)
    lower, upper = bounds
    return float(np.mean((values >= lower) & (values <= upper)))
