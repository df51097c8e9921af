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


def plot_belief_spaces(spaces_by_kind, path):
    """Fig. 3: 2-D projections of the populated B-space coloured by angle and by r(b)."""
    plt = pyplot()
    kinds = sorted(spaces_by_kind)
    fig, axes = plt.subplots(len(kinds), 2, figsize=(9, 3.8 * len(kinds)), squeeze=False)
    for row, kind in zip(axes, kinds, strict=True):
        space = spaces_by_kind[kind]
        xy = _projection(space.states_)
        for ax, values, title, cmap in (
            (row[0], space.labels_, "angle label (deg)", "RdYlBu"),
            (row[1], space.spread_, "label spread r(b) (deg)", "magma_r"),
        ):
            points = ax.scatter(xy[:, 0], xy[:, 1], c=values, s=4, cmap=cmap)
            fig.colorbar(points, ax=ax, label=title)
            ax.set_title(f"{kind}: {title}")
            ax.set_xlabel("PC 1")
            ax.set_ylabel("PC 2")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_filtering_and_goals(filtering, executions, goals, path, max_sequences=4):
    """Fig. 4: filtered label vs ground truth per held-out sequence, and closed-loop runs.

    The first ``max_sequences`` held-out sequences are drawn (the paper's 4); the filtering
    table holds all of them.
    """
    plt = pyplot()
    sequences = sorted(filtering["sequence"].unique())[:max_sequences]
    fig, axes = plt.subplots(len(sequences) + 1, 1, figsize=(9, 2.4 * (len(sequences) + 1)))
    for ax, sequence in zip(axes[:-1], sequences, strict=True):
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
    ax = axes[-1]
    time = np.arange(1, len(executions) + 1)
    ax.plot(time, executions["label"], ".-", color="tab:blue")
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
    ax.set_title("closed-loop execution of the four goals")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_value_functions(space, goals, path):
    """Fig. 5: value of every embedded state after value iteration, one panel per goal."""
    plt = pyplot()
    xy = _projection(space.states_)
    fig, axes = plt.subplots(1, len(goals), figsize=(4 * len(goals), 3.6), squeeze=False)
    for ax, goal in zip(axes[0], goals, strict=True):
        values = space.plan(goal).values_
        negative = values < 0
        points = ax.scatter(
            xy[~negative, 0], xy[~negative, 1], c=values[~negative], s=4, cmap="jet"
        )
        ax.scatter(xy[negative, 0], xy[negative, 1], c="violet", s=4, label="negative value")
        fig.colorbar(points, ax=ax)
        ax.set_title(goal.name)
        ax.set_xlabel("PC 1")
    axes[0, 0].set_ylabel("PC 2")
    axes[0, 0].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
