"""A new experiment plugs in with its own files only: DAG, run index, report, sweep notebook.

The toy experiment below (a known POMDP as the world; a TPSR and the memoryless predictor
as its two models) is written into a copy of the tiny run's working directory: one module
with its declaration and ``run_point``, one ``.smk`` and one script. Nothing else is edited.
"""

import shutil
from pathlib import Path

import nbformat
import numpy as np
import pandas as pd
import pytest
import yaml
from tiny_workflow import REPO, run_snakemake

pytestmark = [pytest.mark.workflow, pytest.mark.drake, pytest.mark.notebooks]

TOY_MODULE = '''
"""Toy experiment: total variation of one-step predictions to the exact Bayes filter."""
import numpy as np
import pandas as pd
from pomdp import RandomPOMDP

from psrcore.experiments.declaration import Experiment, Metric
from psrcore.experiments.sweeps import Sweep, points
from psrcore.tpsr import TPSR

DECLARATION = Experiment(
    name="toy",
    category="Toy POMDP",
    method_axis="model",
    methods=("tpsr", "memoryless"),
    point_rule="toy_point",
    metrics=(Metric("total_variation", "scores.csv"),),
    targets=("results/tables/toy_scores.csv",),
)


def sweep(config):
    """Both models, two seeds each."""
    return Sweep(points([(m, s) for m in DECLARATION.methods for s in (0, 1)], ["model", "seed"]))


def run_point(point, n_train=10000, n_test=300):
    pomdp, rng = RandomPOMDP(seed=0), np.random.default_rng(point["seed"])
    train, test = pomdp.sample(n_train, rng), pomdp.sample(n_test, rng)
    truth = pomdp.predictions(test, np.roll(test.actions, -1))[:-1]
    if point["model"] == "tpsr":
        model = TPSR(rank=3, window=2, n_centers=100, obs_kernel="delta").fit(train)
        states = model.filter(test, on_invalid="restart")[:-1]
        predicted = np.array([model.observation_distribution(b, a)
                              for b, a in zip(states, test.actions[1:])])
    else:
        counts = np.ones((pomdp.n_actions, 3))
        np.add.at(counts, (train.actions, train.observations), 1)
        predicted = (counts / counts.sum(axis=1, keepdims=True))[test.actions[1:]]
    value = 0.5 * np.abs(predicted - truth).sum(axis=1).mean()
    return pd.DataFrame({"experiment": ["toy"], "method": [point["model"]],
                         "seed": [point["seed"]], "metric": ["total_variation"],
                         "value": [value]})
'''

TOY_RULES = """
from toy_experiment import DECLARATION as TOY_DECLARATION
from toy_experiment import sweep as toy_sweep

TOY_SPACE = space(toy_sweep(config).test)
register_experiment(TOY_DECLARATION, TOY_SPACE)


rule toy_point:
    output:
        scores=f"results/toy/{TOY_SPACE.wildcard_pattern}/scores.csv",
        params=f"results/toy/{TOY_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/toy_point/{TOY_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/toy_point/{TOY_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        point=TOY_SPACE.instance,
    script:
        "../scripts/toy_point.py"


rule toy_tables:
    input:
        point_files("toy", "scores.csv", TOY_SPACE),
    output:
        report("results/tables/toy_scores.csv", category=TOY_DECLARATION.category),
    log:
        "results/logs/toy_tables.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/toy_tables.py"
"""

TOY_POINT = """
from toy_experiment import run_point
from psrcore.selection import point_values
from psrcore.utils import save_run_params, write_table

write_table(run_point(point_values(snakemake.params.point)), snakemake.output.scores)
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)
"""

TOY_TABLES = """
import pandas as pd
from psrcore.utils import write_table

write_table(pd.concat(map(pd.read_csv, snakemake.input)), snakemake.output[0])
"""


def _copy_with_plugin(tiny_run, tmp_path_factory, name, module, text):
    """A copy of the tiny run's folder with ``plugins/<module>.py``: (workdir, plugins)."""
    workdir = tmp_path_factory.mktemp(name) / "run"
    shutil.copytree(tiny_run, workdir, symlinks=True)
    plugins = workdir / "plugins"
    plugins.mkdir()
    (plugins / f"{module}.py").write_text(text)
    return workdir, plugins


@pytest.fixture(scope="module")
def plugged(tiny_run, tmp_path_factory):
    """A copy of the tiny run with the toy experiment's own files added, run to the end."""
    workdir, plugins = _copy_with_plugin(
        tiny_run, tmp_path_factory, "plugin", "toy_experiment", TOY_MODULE
    )
    shutil.copy(REPO / "tests" / "pomdp.py", plugins)
    (workdir / "workflow" / "rules" / "toy.smk").write_text(TOY_RULES)
    (workdir / "workflow" / "scripts" / "toy_point.py").write_text(TOY_POINT)
    (workdir / "workflow" / "scripts" / "toy_tables.py").write_text(TOY_TABLES)
    env = {"PYTHONPATH": str(plugins)}
    result = run_snakemake(workdir, "--cores", "2", env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    report = run_snakemake(workdir, "--cores", "2", "--report", "results/report.html", env=env)
    assert report.returncode == 0, report.stderr[-3000:]
    return workdir


def test_toy_experiment_runs_and_beats_the_memoryless_predictor(plugged):
    scores = pd.read_csv(plugged / "results" / "tables" / "toy_scores.csv")
    assert len(scores) == 4
    means = scores.groupby("method")["value"].mean()
    assert means["tpsr"] < means["memoryless"]


def test_toy_experiment_is_in_the_run_index_and_the_report(plugged):
    index = pd.read_parquet(plugged / "results" / "tables" / "runs.parquet")
    toy = index[index["experiment"] == "toy"]
    assert sorted(toy["method"]) == ["memoryless", "memoryless", "tpsr", "tpsr"]
    assert toy["total_variation"].notna().all() and (toy["rule"] == "toy_point").all()
    assert (plugged / "results" / "tables" / "toy_runs.csv").exists()
    assert "Toy POMDP" in (plugged / "results" / "report.html").read_text()


def test_toy_experiment_is_in_the_sweep_notebook(plugged, monkeypatch):
    from nbconvert.preprocessors import ExecutePreprocessor  # seconds to import: not at collection

    monkeypatch.setenv("PSR_RESULTS", str(plugged / "results"))
    folder = plugged / "workflow" / "notebooks"
    notebook = nbformat.read(folder / "sweep_explorer.ipynb", as_version=4)
    ExecutePreprocessor(timeout=300, kernel_name="python3").preprocess(
        notebook, {"metadata": {"path": folder}}
    )
    text = [
        output.get("data", {}).get("text/plain", "") + output.get("text", "")
        for cell in notebook.cells
        for output in cell.get("outputs", [])
    ]
    assert any("toy" in chunk for chunk in text)


def test_plugin_files_are_the_only_additions(plugged):
    added = {path.name for path in (plugged / "workflow" / "rules").glob("*.smk")} - {
        path.name for path in (REPO / "workflow" / "rules").glob("*.smk")
    }
    assert added == {"toy.smk"}
    snakefile = Path("workflow", "Snakefile")
    assert (plugged / snakefile).read_text() == (REPO / snakefile).read_text()


TOY_MODEL = '''
"""A toy model: the catalogue's indicator TPSR at window 2, with its own rank grid."""
from psrcore.models import Hyperparameter, ModelEntry, model_entry, register


def build(world, params, seed, encodings):
    settings = {**params, "rank": params["toy_rank"], "window": 2, "indicator_lengths": "window"}
    return model_entry("tpsr_indicator").build(world, settings, seed, encodings)


register(ModelEntry(
    "toy_tpsr", "the indicator TPSR at window 2", build,
    (Hyperparameter("toy_rank", "an integer >= 1", lambda v: v >= 1, (2, 3)),),
))
'''


@pytest.fixture(scope="module")
def model_plugged(tiny_run, tmp_path_factory):
    """A copy of the tiny run with a toy model in its own file, named in the config lists."""
    workdir, plugins = _copy_with_plugin(
        tiny_run, tmp_path_factory, "model_plugin", "toy_model", TOY_MODEL
    )
    config_path = workdir / "config" / "config.yaml"
    config = yaml.safe_load(config_path.read_text())
    section = config["compare"]
    section["models"].append("toy_tpsr")
    section["tune"]["toy_rank"] = [2, 3]
    section["model_plugins"] = ["toy_model"]
    config_path.write_text(yaml.safe_dump(config))
    # the other cells' params hold the config lists: rerun for new files and input sets only
    # (the toy's jobs, the selection, the points that read it, the tables)
    result = run_snakemake(workdir, "compare", "srl", "--cores", "2", "--rerun-triggers",
                           "mtime", "input", env={"PYTHONPATH": str(plugins)})  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    return workdir


def test_a_model_in_its_own_file_is_tuned_and_scored_in_compare(model_plugged):
    tables = model_plugged / "results" / "tables"
    matrix = pd.read_csv(tables / "compare.csv")
    toy = matrix[matrix["model"] == "toy_tpsr"]
    assert set(toy["world"]) == {"tiger", "inhand", "wam"}
    selection = pd.read_csv(tables / "compare_selection.csv")
    candidates = selection[selection["method"] == "toy_tpsr"]
    assert (
        set(candidates["toy_rank"]) == {2, 3} and candidates["chosen"].sum() == len(candidates) / 2
    )  # one choice per world and training size
    # its rows are scored like every other model's
    scored = toy[toy["metric"] == "normalised_squared_error"]
    assert np.isfinite(scored["value"]).all() and len(scored) == 4  # tiger 2 sizes, inhand, wam


def test_a_model_in_its_own_file_is_in_the_srl_table(model_plugged):
    tables = model_plugged / "results" / "tables"
    table = pd.read_csv(tables / "srl_table.csv")
    toy = table[table["method"] == "compare_toy_tpsr"]
    assert sorted(toy["data"]) == ["inhand", "wam"]  # compare's Drake worlds
    scores = pd.read_csv(tables / "srl_scores.csv")
    toy_scores = scores[scores["method"] == "compare_toy_tpsr"]
    assert toy_scores["value"].notna().all() and set(toy_scores["metric"]) >= {"knn_mse", "gtc"}
    # its states come from its compare fits: one artifact per key (tiger's two training sizes,
    # inhand's and wam's one; one seed), each read by the srl job of its world
    fitted = (model_plugged / "results" / "models" / "compare").glob(
        "world~*/model~toy_tpsr/train_size~*/seed~*/model.npz")  # fmt: skip
    assert len(list(fitted)) == 4
