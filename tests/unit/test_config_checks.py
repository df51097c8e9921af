"""Bad configs fail in-process with a message naming the key: the schema, then every
experiment's check_config and the worlds' dataclasses, as the workflow runs them before any
job (tests/workflow/test_workflow.py keeps one subprocess case of each kind)."""

import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate
from tiny_workflow import REPO, TINY, tiny_with

from psrcore.experiments import arcube, compare_sweep, inhand, srl, wam

SCHEMA = str(REPO / "workflow" / "schemas" / "config.schema.yaml")
# in the order the Snakefile includes them (workflow/rules/*.smk, sorted)
EXPERIMENT_CHECKS = (arcube, compare_sweep, inhand, srl, wam)
WORLDS = {
    "inhand": "envs_drake.inhand_params:InHandParams",
    "wam": "envs_drake.wam_params:WamParams",
}


def check_config(config):
    """What the workflow checks before any job: the schema (which fills its defaults), each
    experiment's cross-key checks and each Drake world's overrides."""
    validate(config, SCHEMA)
    for module in EXPERIMENT_CHECKS:
        module.check_config(config)
    for kind, scenario in WORLDS.items():
        module_name, name = scenario.split(":")
        params = getattr(pytest.importorskip(module_name), name)
        params.check_overrides(f"{kind}.world", config[kind]["world"])


def test_the_tiny_config_passes():
    check_config(yaml.safe_load(yaml.safe_dump(TINY)))


@pytest.mark.parametrize(
    ("config", "named"),
    [
        (tiny_with(["arcube", "n_objects"], [0, 10]), "['arcube']['n_objects'][0]"),
        (
            tiny_with(["arcube", "planners"], ["greedy_mi", "oracle"]),
            "arcube.planners='oracle' must be one of",
        ),
        (tiny_with(["arcube", "trails"], 3), "'trails' was unexpected"),
        (tiny_with(["arcube", "trials"], "ten"), "['arcube']['trials']"),
        (tiny_with(["arcube", "detection_noise"], 0.7), "['arcube']['detection_noise']"),
        (tiny_with(["arcube", "fig7", "n_objects"], 50), "arcube.fig7.n_objects=50"),
        (tiny_with(["inhand", "n_windows"], [500]), "inhand.n_windows=500"),
        (
            tiny_with(["arcube", "fig5", "planner"], "oracle"),
            "fig5.planner='oracle' must be",
        ),
        (
            tiny_with(["inhand", "policies"], ["paper", "greedy"]),
            "policies='greedy' must be",
        ),
        (tiny_with(["wam", "methods"], ["hsepsr", "gp"]), "wam.methods='gp' must be one of"),
        (tiny_with(["srl", "inhand", "features"], "fourier"), "srl.inhand.features='fourier' must"),
        (
            tiny_with(["inhand", "features"], ["fourier"]),
            "inhand.features='fourier' must be one of ['rbf', 'string']",
        ),
        (tiny_with(["inhand", "tune", "width"], [1.0]), "inhand.tune.width is not tunable"),
        (tiny_with(["wam", "tune", "observation_ridge"], [0]), "candidate 0 must be a number > 0"),
        (tiny_with(["inhand", "paper_rules"], ["decay"]), "inhand.paper_rules: 'decay' must be"),
        (tiny_with(["inhand", "data", "validation_sequences"], 0), "validation split is empty"),
        (tiny_with(["inhand", "data", "validation_seed"], 5), "inhand validation seeds [5, 6)"),
        (
            tiny_with(["inhand", "data", "validation_loops"], 0),
            "['inhand']['data']['validation_loops']",
        ),
        (tiny_with(["inhand", "plan_tune"], {}), "config key inhand.space.n_neighbors is missing"),
        (tiny_with(["wam", "data", "test_seed"], 7), "wam test seeds [7, 8) overlap"),
        (tiny_with(["srl", "k"], 0), "['srl']['k']"),
        (tiny_with(["srl", "seeds"], [0, 7]), "srl.seeds=7 must be one of compare.seeds"),
        (tiny_with(["wam", "train_sizes"], [500]), "wam.train_sizes=500"),
        (tiny_with(["inhand", "world"], {"squeze_force": 3.0}), "unknown key(s) 'squeze_force'"),
        (tiny_with(["inhand", "world"], {"contact": {"pad_frction": 1}}), "key(s) 'pad_frction'"),
        (tiny_with(["wam", "world"], {"plant": {"timestep": 0.01}}), "unknown key(s) 'timestep'"),
        (
            tiny_with(["inhand", "world"], {"squeeze_force": -1}),
            "config key inhand.world: InHandParams.squeeze_force=-1 must be",
        ),
        (
            tiny_with(["wam", "world"], {"image_width": 3}),
            "config key wam.world: WamParams.image_width=3 must be",
        ),
        (
            tiny_with(["inhand", "closed_loop_windows"], [21]),
            "inhand.closed_loop_windows=21 must be one of inhand.n_windows",
        ),
        (tiny_with(["compare", "worlds"], ["tiger", "mars"]), "compare.worlds='mars' must be"),
        (tiny_with(["compare", "models"], ["oracle"]), "compare.models='oracle' must be"),
        (tiny_with(["compare", "tune", "rank"], [0]), "candidate 0 must be an integer >= 1"),
        (tiny_with(["compare", "inhand", "train_sizes"], [41]), "compare.inhand.train_sizes=41"),
        (tiny_with(["compare", "pomdp", "data", "test_seed"], 40), "compare test seeds [40, 41)"),
        (tiny_with(["compare", "seeds"], [0, 10]), "compare validation seeds [50, 51) overlap"),
    ],
)
def test_a_bad_config_names_its_key(config, named):
    with pytest.raises((ValueError, WorkflowError)) as raised:
        check_config(config)
    assert named in str(raised.value)
