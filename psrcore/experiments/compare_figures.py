"""Figures of the comparison matrix: the normalised-error heatmap and the learning curves."""

import numpy as np

from psrcore.utils.plotting import pyplot

_METRIC = "normalised_error"


def _means(summary, metric=_METRIC):
    rows = summary[(summary["metric"] == metric) & summary["mean"].notna()]
    return rows.astype({"train_size": int})


def plot_heatmap(summary, models, worlds, path):
    """Normalised one-step error, models x worlds, at each world's largest training size.

    Cells without a value (a model that cannot run on the world) are grey and say why in
    ``compare_summary.md``; 1 is the memoryless predictor.
    """
    rows = _means(summary)
    grid = np.full((len(models), len(worlds)), np.nan)
    for j, world in enumerate(worlds):
        at_world = rows[rows["world"] == world]
        if at_world.empty:
            continue
        largest = at_world[at_world["train_size"] == at_world["train_size"].max()]
        for i, model in enumerate(models):
            value = largest.loc[largest["model"] == model, "mean"]
            grid[i, j] = value.iloc[0] if len(value) else np.nan
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(1.1 * len(worlds) + 2.5, 0.5 * len(models) + 1.5))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=max(1.0, np.nanmax(grid)))
    for (i, j), value in np.ndenumerate(grid):
        text = "n/a" if np.isnan(value) else f"{value:.2f}"
        ax.text(j, i, text, ha="center", va="center", fontsize="x-small", color="w")
    ax.set_xticks(range(len(worlds)), worlds, rotation=45, ha="right")
    ax.set_yticks(range(len(models)), models)
    fig.colorbar(image, ax=ax, label="error / memoryless error")
    ax.set_title("one-step prediction error while filtering (largest training size)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_learning_curves(summary, models, worlds, path):
    """Normalised error against training steps, one panel per world, 95% intervals over seeds."""
    rows = _means(summary)
    plt = pyplot()
    n_cols = min(4, len(worlds))
    n_rows = -(-len(worlds) // n_cols)
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(3.2 * n_cols, 2.6 * n_rows), squeeze=False, sharey=False
    )
    for ax, world in zip(axes.flat, worlds, strict=False):
        for k, model in enumerate(models):
            curve = rows[(rows["world"] == world) & (rows["model"] == model)]
            curve = curve.sort_values("train_size")
            if curve.empty:
                continue
            x = curve["train_size"].to_numpy()
            ax.plot(x, curve["mean"], "o-", color=f"C{k}", label=model, ms=3)
            ax.fill_between(x, curve["ci95_low"], curve["ci95_high"], color=f"C{k}", alpha=0.2)
        ax.set_xscale("log")
        ax.set_title(world, fontsize="small")
        ax.set_xlabel("training steps")
        ax.set_ylabel("error / memoryless")
    for ax in list(axes.flat)[len(worlds) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(models), fontsize="small")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
