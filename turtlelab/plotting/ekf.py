"""Figures of a localisation run: paths with covariance ellipses, errors with their 2-sigma band, NEES.

Each function draws on the axes it is given and returns them.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from ..frames import wrap_angle
from ..localisation.consistency import chi2_bounds, chi2_quantile, nees
from .runs import plot_trace

__all__ = ["covariance_ellipse", "plot_localisation", "plot_errors", "plot_nees", "draw_ekf_tuning"]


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


def ellipse_outlines(means_xy, covariances_xy, probability: float = 0.95, *, points: int = 48) -> np.ndarray:
    """The outlines of n ``probability`` ellipses, (n * (points + 1), 2), separated by a row of NaN.

    means (n, 2), covariances (n, 2, 2). With P = L L^T (Cholesky), the ellipse
    (p - mu)^T P^-1 (p - mu) = chi2_2(probability) is  p = mu + sqrt(chi2_2(probability)) L u
    for u on the unit circle. One line for all of them: a panel moves it with set_data.
    """
    means = np.asarray(means_xy, dtype=float).reshape(-1, 2)
    L = np.linalg.cholesky(np.asarray(covariances_xy, dtype=float).reshape(-1, 2, 2))
    angles = np.linspace(0.0, 2.0 * np.pi, points)
    circle = np.sqrt(chi2_quantile(probability, 2)) * np.stack([np.cos(angles), np.sin(angles)])  # (2, points)
    outlines = means[:, None, :] + np.swapaxes(L @ circle, 1, 2)  # (n, points, 2)
    gaps = np.full((len(means), 1, 2), np.nan)
    return np.concatenate([outlines, gaps], axis=1).reshape(-1, 2)


def plot_localisation(trace, history, ax, *, every_s: float = 2.0, scale: float = 10.0, probability: float = 0.95):
    """Ground truth, odometry and the EKF's path, with its position ellipses every ``every_s`` seconds.

    The ellipses are drawn ``scale`` times enlarged (they are millimetres wide next to the posts).
    """
    plot_trace(trace, ax, legend=False)
    _ellipses_every(history, ax, every_s=every_s, scale=scale, probability=probability)
    ax.plot([], [], color="tab:purple", lw=0.8, label=f"{probability:.0%} ellipse ×{scale:g}, every {every_s:g} s")
    for line in ax.lines:
        if line.get_label() == "estimate":
            line.set_label("EKF estimate")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncols=2, fontsize="small", frameon=False)  # below: it hides nothing
    ax.set_title(f"EKF path, {probability:.0%} position ellipses ×{scale:g}")
    return ax


def plot_errors(trace, history, axes):
    """Estimation error of odometry and EKF against ground truth, x, y and theta over time,
    with the EKF's +-2 sigma band (three axes)."""
    truth = trace.truth[: len(history)]
    labels = ("x error [m]", "y error [m]", "θ error [rad]")
    sigma = history.sigma
    for i, ax in enumerate(axes):
        odo = trace.odometry[: len(history), i] - truth[:, i]
        est = history.x[:, i] - truth[:, i]
        if i == 2:
            odo, est = wrap_angle(odo), wrap_angle(est)
        ax.fill_between(history.t_s, -2 * sigma[:, i], 2 * sigma[:, i], color="tab:purple", alpha=0.2, label="EKF ±2σ")
        ax.plot(history.t_s, odo, "--", color="tab:orange", label="odometry")
        ax.plot(history.t_s, est, color="tab:purple", label="EKF")
        ax.set_ylabel(labels[i])
        if ax is not axes[-1]:
            ax.sharex(axes[-1])
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t [s]")
    # above the top plot, where it covers no curve
    axes[0].legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=3, fontsize="small", frameon=False)
    return axes


def plot_nees(trace, history, ax, *, probability: float = 0.95):
    """NEES per step with the two-sided chi-square(3) band holding ``probability``."""
    values = nees(trace.truth[: len(history)], history.x, history.P)
    lower, upper = chi2_bounds(3, probability)
    ax.semilogy(history.t_s, values, ".", ms=2, color="tab:purple", label="NEES")
    ax.axhline(lower, color="k", ls=":", label=f"{probability:.0%} chi-square(3) band")
    ax.axhline(upper, color="k", ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("NEES (log scale)")
    ax.legend(loc="lower right", fontsize="small")
    return ax


def draw_ekf_tuning(result, figure, *, probability: float = 0.95, every_s: float = 2.0, scale: float = 10.0):
    """Lab 04's tuning panel: the EKF's path with its ellipses (left) and its NEES (right).

    ``result`` is ``(trace, ekf)``. Returns ``refresh(result)``, which moves the estimate,
    the ellipses, the NEES points and the titles to a new filter over the same run (the
    sliders change Q and R, not the robot's run) and returns the artists it changed, so a
    slider change draws only those. The figure gets fixed margins (no layout engine): the
    layout pass would cost more than the redraw.
    """
    trace, ekf = result
    figure.set_layout_engine("none")
    ax_path = figure.add_subplot(figure.add_gridspec(1, 1, left=0.055, right=0.42, bottom=0.2, top=0.91)[0, 0])
    ax_nees = figure.add_subplot(figure.add_gridspec(1, 1, left=0.52, right=0.985, bottom=0.2, top=0.91)[0, 0])
    plot_trace(trace, ax_path, estimate=False, legend=False)
    (estimate_line,) = ax_path.plot(*ekf.history.x[:, :2].T, ":", color="tab:purple", label="EKF estimate")
    # all the ellipses as one line: a change moves it (set_data), no patch is made or removed
    (ellipse_line,) = ax_path.plot([], [], color="tab:purple", lw=0.8, label=f"{probability:.0%} ellipse ×{scale:g}, every {every_s:g} s", scalex=False, scaley=False)
    ax_path.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2, fontsize="small", frameon=False)
    ax_path.set_title(f"EKF path, {probability:.0%} position ellipses ×{scale:g}", y=1.0)
    lower, upper = chi2_bounds(3, probability)
    (nees_points,) = ax_nees.semilogy([], [], ".", ms=2, color="tab:purple", label="NEES")
    ax_nees.axhline(lower, color="k", ls=":", label=f"{probability:.0%} chi-square(3) band")
    ax_nees.axhline(upper, color="k", ls=":")
    ax_nees.set_xlim(0.0, max(float(trace.t_s[-1]) if len(trace) else 1.0, 1.0))
    ax_nees.set_ylim(1e-3, 1e3)  # fixed: a change never rescales, so it never redraws the ticks
    ax_nees.set_xlabel("t [s]")
    ax_nees.set_ylabel("NEES (log scale)")
    ax_nees.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2, fontsize="small", frameon=False)
    truth = trace.truth

    def refresh(new_result):
        _, new_ekf = new_result
        history = new_ekf.history
        estimate_line.set_data(*history.x[:, :2].T)
        shown = _every(history.t_s, every_s)
        ellipse_line.set_data(*ellipse_outlines(history.x[shown, :2], scale**2 * history.P[shown, :2, :2], probability).T)
        values = nees(truth[: len(history)], history.x, history.P)
        nees_points.set_data(history.t_s, np.clip(values, 1.1e-3, 0.9e3))  # off-scale points on the edge
        inside = float(np.mean((values >= lower) & (values <= upper))) if len(values) else 0.0
        rms_mm = 1000 * float(np.sqrt(np.mean(np.sum((history.x[:, :2] - truth[: len(history), :2]) ** 2, axis=1))))
        ax_nees.set_title(f"NEES: {inside:.0%} of the steps in the band; RMS error {rms_mm:.1f} mm", y=1.0)
        return [estimate_line, nees_points, ax_nees.title, ellipse_line]

    refresh(result)
    return refresh


def _every(t_s, every_s: float) -> list[int]:
    """The steps of the times ``t_s`` [s] at least ``every_s`` apart, the first included."""
    shown = []
    next_t = t_s[0] if len(t_s) else 0.0
    for k, t in enumerate(t_s):
        if t + 1e-9 >= next_t:
            shown.append(k)
            next_t = t + every_s
    return shown


def _ellipses_every(history, ax, *, every_s: float, scale: float, probability: float) -> list:
    """Position ellipses of ``history`` every ``every_s`` seconds, added to ``ax``; returns them."""
    x, P = history.x, history.P
    return [ax.add_patch(covariance_ellipse(x[k, :2], scale**2 * P[k, :2, :2], probability, color="tab:purple", lw=0.8)) for k in _every(history.t_s, every_s)]
