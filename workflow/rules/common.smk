# Cross-key config checks, sweep tables and input functions shared by the rules.
import itertools

import pandas as pd
from snakemake.utils import Paramspace

ARCUBE = config["arcube"]


def _require_member(key, value, allowed_key, allowed):
    if value not in allowed:
        raise ValueError(
            f"config key {key}={value!r} must be one of {allowed_key}={allowed}"
        )


_require_member(
    "arcube.fig7.n_objects",
    ARCUBE["fig7"]["n_objects"],
    "arcube.n_objects",
    ARCUBE["n_objects"],
)

ARCUBE_SPACE = Paramspace(
    pd.DataFrame(
        list(
            itertools.product(ARCUBE["n_objects"], ARCUBE["planners"], ARCUBE["seeds"])
        ),
        columns=["n_objects", "planner", "seed"],
    )
)
ARCUBE_PLANNER_PARAMS = {
    key: ARCUBE[key]
    for key in (
        "detection_noise",
        "entropy_threshold",
        "max_actions",
        "lookahead_depth",
    )
}


wildcard_constraints:
    n_objects=r"\d+",
    seed=r"\d+",
    planner="|".join(ARCUBE["planners"]),


def arcube_point_files(name, space=ARCUBE_SPACE):
    """The file ``name`` of every sweep point in ``space`` (default: the whole sweep)."""
    return [f"results/arcube/{instance}/{name}" for instance in space.instance_patterns]


def get_fig7_steps(wildcards):
    """Step tables of the Fig. 7 size, every planner, the first seed."""
    space = Paramspace(
        ARCUBE_SPACE.dataframe.query(
            f"n_objects == {ARCUBE['fig7']['n_objects']} and seed == {ARCUBE['seeds'][0]}"
        )
    )
    return arcube_point_files("steps.csv", space)


def arcube_targets():
    return [
        "results/tables/arcube_summary.csv",
        "results/tables/arcube_fig5_posterior.csv",
        "results/tables/arcube_fig8.csv",
        "results/figures/arcube_fig7_entropy.png",
        "results/figures/arcube_fig8_scaling.png",
    ]


def bench_targets():
    return ["results/bench/arcube_planner.json", "results/bench/tpsr.json"]
