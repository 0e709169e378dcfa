"""Figures of a localisation run: paths with covariance ellipses, errors with their 2-sigma band, NEES.

Each function draws on the axes it is given and returns them.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from ..frames import wrap_angle
from ..localisation.consistency import chi2_bounds, chi2_quantile, nees
from .runs import plot_trace

__all__ = ["covariance_ellipse", "plot_localisation", "plot_errors", "plot_nees"]


def covariance_ellipse(mean_xy, covariance_xy, probability: float = 0.95, **style) -> Ellipse:
    """The ellipse holding ``probability`` of a 2-D Gaussian (mean (2,), covariance (2, 2)).

    Its axes lie along the eigenvectors of the covariance, with half-lengths
    sqrt(lambda_i * chi2_2(probability)).
    """
    eigenvalues, eigenvectors = np.linalg.eigh(np.asarray(covariance_xy, dtype=float))
    scale = chi2_quantile(probability, 2)
    minor, major = 2.0 * np.sqrt(np.maximum(eigenvalues, 0.0) * scale)  # eigh sorts ascending
    angle_deg = np.degrees(np.arctan2(eigenvectors[1, 1], eigenvectors[0, 1]))  # the major axis
    return Ellipse(mean_xy, width=major, height=minor, angle=angle_deg, fill=False, **style)


def plot_localisation(trace, history, ax, *, every_s: float = 2.0, scale: float = 10.0, probability: float = 0.95):
    """Ground truth, odometry and the EKF's path, with its position ellipses every ``every_s`` seconds.

    The ellipses are drawn ``scale`` times enlarged (they are millimetres wide next to the posts).
    """
    plot_trace(trace, ax)
    t, x, P = history.t_s, history.x, history.P
    next_t = t[0] if len(t) else 0.0
    for k in range(len(t)):
        if t[k] + 1e-9 >= next_t:
            ax.add_patch(covariance_ellipse(x[k, :2], scale**2 * P[k, :2, :2], probability, color="tab:purple", lw=0.8))
            next_t = t[k] + every_s
    ax.set_title(f"EKF path, {probability:.0%} position ellipses x{scale:g}")
    return ax


def plot_errors(trace, history, axes):
    """Estimation error of odometry and EKF against ground truth, x, y and theta over time,
    with the EKF's +-2 sigma band (three axes)."""
    truth = trace.truth[: len(history)]
    labels = ("x error [m]", "y error [m]", "theta error [rad]")
    sigma = history.sigma
    for i, ax in enumerate(axes):
        odo = trace.odometry[: len(history), i] - truth[:, i]
        est = history.x[:, i] - truth[:, i]
        if i == 2:
            odo, est = wrap_angle(odo), wrap_angle(est)
        ax.fill_between(history.t_s, -2 * sigma[:, i], 2 * sigma[:, i], color="tab:purple", alpha=0.2, label="EKF +-2 sigma")
        ax.plot(history.t_s, odo, "--", color="tab:orange", label="odometry")
        ax.plot(history.t_s, est, color="tab:purple", label="EKF")
        ax.set_ylabel(labels[i])
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(loc="best", fontsize="small")
    return axes


def plot_nees(trace, history, ax, *, probability: float = 0.95):
    """NEES per step with the two-sided chi-square(3) band holding ``probability``."""
    values = nees(trace.truth[: len(history)], history.x, history.P)
    lower, upper = chi2_bounds(3, probability)
    ax.semilogy(history.t_s, values, ".", ms=2, color="tab:purple", label="NEES")
    ax.axhline(lower, color="k", ls=":", label=f"{probability:.0%} chi-square(3) band")
    ax.axhline(upper, color="k", ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("NEES")
    ax.legend(loc="lower right", fontsize="small")
    return ax
