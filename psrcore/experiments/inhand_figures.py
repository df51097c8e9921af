"""Figures of the in-hand experiment, rebuilt after paper 000 Figs. 2(c), 3, 4 and 5."""

import numpy as np
from sklearn.decomposition import PCA

from psrcore.utils.plotting import pyplot


def plot_feature_vectors(features_by_kind, path, n_windows=300):
    """Fig. 2(c): indicative feature vectors (columns) over training windows, per feature kind."""
    plt = pyplot()
    kinds = sorted(features_by_kind)
    fig, axes = plt.subplots(len(kinds), 1, figsize=(9, 2.6 * len(kinds)), squeeze=False)
    for ax, kind in zip(axes[:, 0], kinds, strict=True):
        phi_H = features_by_kind[kind][:n_windows, :-1]  # drop the constant feature
        ax.imshow(phi_H.T, aspect="auto", interpolation="nearest", cmap="viridis")
        ax.set_title(f"{kind} indicative features")
        ax.set_ylabel("kernel centre")
    axes[-1, 0].set_xlabel("training window (step)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _projection(states):
    return PCA(n_components=2).fit_transform(states)


def _robust_limits(xy, quantile=0.01, margin=0.05):
    """Axis limits ((x_low, x_high), (y_low, y_high)) of the central points of ``xy``.

    The ``quantile`` and ``1 - quantile`` quantiles per axis, widened by ``margin`` of their
    range, so that a few far states do not squeeze the rest into a corner.
    """
    low, high = np.quantile(xy, [quantile, 1.0 - quantile], axis=0)
    pad = margin * np.maximum(high - low, 1e-12)
    return tuple(zip(low - pad, high + pad, strict=True))


def _scatter_within(ax, xy, limits, c, **scatter):
    """Scatter ``xy`` inside ``limits`` coloured by ``c`` (one colour, or one value per point);
    points outside are drawn clipped to the frame as black crosses, and their count is returned."""
    low, high = np.array(limits).T  # (x_low, y_low), (x_high, y_high)
    inside = np.all((xy >= low) & (xy <= high), axis=1)
    colours = c if isinstance(c, str) else np.asarray(c)[inside]
    points = ax.scatter(xy[inside, 0], xy[inside, 1], c=colours, **scatter)
    clipped = np.clip(xy[~inside], low, high)
    ax.scatter(clipped[:, 0], clipped[:, 1], marker="x", c="k", s=12, linewidths=0.8)
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    return points, int((~inside).sum())


def plot_belief_spaces(spaces_by_kind, path):
    """Fig. 3: 2-D projections of the populated B-space coloured by angle and by r(b)."""
    plt = pyplot()
    kinds = sorted(spaces_by_kind)
    fig, axes = plt.subplots(len(kinds), 2, figsize=(9, 3.8 * len(kinds)), squeeze=False)
    for row, kind in zip(axes, kinds, strict=True):
        space = spaces_by_kind[kind]
        xy = _projection(space.states_)
        limits = _robust_limits(xy)
        for ax, values, title, cmap in (
            (row[0], space.labels_, "angle label (deg)", "RdYlBu"),
            (row[1], space.spread_, "label spread r(b) (deg)", "magma_r"),
        ):
            points, outside = _scatter_within(ax, xy, limits, c=values, s=4, cmap=cmap)
            fig.colorbar(points, ax=ax, label=title)
            ax.set_title(f"{kind}: {title} ({outside} outliers at the frame, x)")
            ax.set_xlabel("PC 1")
            ax.set_ylabel("PC 2")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_filtering_and_goals(filtering, executions, goals, path, max_sequences=4):
    """Fig. 4: filtered label vs ground truth per held-out sequence, and closed-loop runs.

    The first ``max_sequences`` held-out sequences are drawn (the paper's 4); the filtering
    table holds all of them. One closed-loop panel per ``policy`` of ``executions`` (one
    panel if it has no such column), pushes taken for information marked.
    """
    plt = pyplot()
    sequences = sorted(filtering["sequence"].unique())[:max_sequences]
    if "policy" in executions:
        runs = list(executions.groupby("policy", sort=False))
    else:
        runs = [(None, executions)]
    n_panels = len(sequences) + len(runs)
    fig, axes = plt.subplots(n_panels, 1, figsize=(9, 2.4 * n_panels), squeeze=False)
    axes = axes[:, 0]
    for ax, sequence in zip(axes[: len(sequences)], sequences, strict=True):
        rows = filtering[filtering["sequence"] == sequence]
        ax.plot(rows["step"], rows["true_label"], "o", color="0.6", label="vision label")
        ax.plot(
            rows["step"],
            rows["embedded_label"],
            ".-",
            color="tab:blue",
            label="nearest embedded state",
        )
        ax.set_ylabel("angle (deg)")
        ax.set_title(f"held-out sequence {sequence}")
    axes[0].legend(fontsize="small")
    for ax, (policy, run) in zip(axes[len(sequences) :], runs, strict=True):
        _plot_closed_loop(ax, run, goals, policy)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_closed_loop(ax, executions, goals, policy):
    """One closed-loop run: true angle per step over the goals' ranges."""
    time = np.arange(1, len(executions) + 1)
    ax.plot(time, executions["label"], ".-", color="tab:blue", label="angle")
    if "embedded_label" in executions:
        ax.plot(time, executions["embedded_label"], "_", color="0.4", label="read-out")
    if "informative" in executions:
        informative = executions["informative"].to_numpy(dtype=bool)
        ax.plot(time[informative], executions["label"].to_numpy()[informative], "o",
                mfc="none", color="tab:red", label="push for information")  # fmt: skip
    for goal_index, goal in enumerate(goals):
        steps = time[executions["goal_index"].to_numpy() == goal_index]
        if len(steps):  # the goal's range as a bar over the steps spent on it
            span = [steps[0] - 0.5, steps[-1] + 0.5]
            low, high = max(goal.low, -120.0), min(goal.high, 120.0)
            ax.fill_between(span, low, high, color=f"C{goal_index + 1}", alpha=0.3, lw=0)
            # alternate heights so that the names of short goals do not overlap
            ax.text(steps[0], 115 - 14 * (goal_index % 2), goal.name, fontsize="small", va="top")
    ax.set_ylim(-120, 120)
    ax.set_xlabel("step")
    ax.set_ylabel("angle (deg)")
    named = "" if policy is None else f", policy {policy}"
    ax.set_title(f"closed-loop execution of the four goals{named}")
    ax.legend(fontsize="x-small", loc="lower right")


def plot_value_functions(space, goals, path):
    """Fig. 5: value of every embedded state after value iteration, one panel per goal."""
    plt = pyplot()
    xy = _projection(space.states_)
    limits = _robust_limits(xy)
    fig, axes = plt.subplots(1, len(goals), figsize=(4 * len(goals), 3.6), squeeze=False)
    for ax, goal in zip(axes[0], goals, strict=True):
        values = space.plan(goal).values_
        negative = values < 0
        points, outside = _scatter_within(
            ax, xy[~negative], limits, c=values[~negative], s=4, cmap="jet"
        )
        _, outside_negative = _scatter_within(
            ax, xy[negative], limits, c="violet", s=4, label="negative value"
        )
        fig.colorbar(points, ax=ax)
        ax.set_title(f"{goal.name} ({outside + outside_negative} outliers at the frame, x)")
        ax.set_xlabel("PC 1")
    axes[0, 0].set_ylabel("PC 2")
    axes[0, 0].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
