# Paper 000: TPSR in-hand manipulation in the Drake world (envs_drake/inhand.py).
# Splits: training chunks, validation and test sequences (disjoint seeds); the tuned values
# are chosen on validation (rule inhand_validate, then select) and only they run on test.
# The plan settings (inhand.plan_tune) are then chosen by closed loops in validation worlds
# (rule inhand_plan_validate, then inhand_plan_select). The sweep, its checks and the values
# the rules derive from the config: psrcore.experiments.inhand.
from psrcore.experiments import inhand as inhand_experiment

INHAND = config["inhand"]
check_world("inhand.world", "envs_drake.inhand_params:InHandParams", INHAND["world"])
INHAND_SWEEP = inhand_experiment.sweep(config)
# test, validation, plan (its candidates), closed_loop and figure points (Sweep.point_sets)
INHAND_SPACES = {key: space(frame) for key, frame in INHAND_SWEEP.point_sets().items()}
INHAND_SPACE = INHAND_SPACES["test"]
INHAND_PLAN_TUNE = INHAND.get("plan_tune", {})
INHAND_TRAIN = inhand_experiment.split_data(INHAND)["train"]
# the fitted TPSR (rule inhand_fit) of a sweep point; inhand_model_file: of a point dict
INHAND_MODEL = f"results/models/inhand/{INHAND_SPACE.wildcard_pattern}/model.npz"
inhand_model_file = INHAND_MODEL.format_map
# targets: the declaration's
register_experiment(
    inhand_experiment.DECLARATION,
    INHAND_SPACE,
    validation_space=INHAND_SPACES["validation"],
    split_data=inhand_experiment.split_data(INHAND),
    point_metrics=inhand_experiment.point_metrics(INHAND),
)


wildcard_constraints:
    features="|".join(inhand_experiment.DECLARATION.methods),
    n_windows=r"\d+",


rule inhand:
    """Paper 000: in-hand TPSR tables, selection and Figs. 2(c), 3, 4, 5."""
    input:
        EXPERIMENTS["inhand"]["targets"],


rule inhand_simulate:
    """One in-hand data file: Drake pushes of one split's seed."""
    output:
        trace="results/inhand/data/{split}~{index}.npz",
        sidecar="results/inhand/data/{split}~{index}.json",
    log:
        "results/logs/inhand_simulate/{split}~{index}.log",
    benchmark:
        "results/benchmarks/inhand_simulate/{split}~{index}.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    threads: 1
    resources:
        **get_resources("inhand_simulate"),
    params:
        world=INHAND["world"],
        seed=lambda wildcards: inhand_experiment.data_seed(
            INHAND, wildcards.split, wildcards.index
        ),
        n_episodes=lambda wildcards: (
            INHAND["data"]["episodes_per_chunk"] if wildcards.split == "train" else 1
        ),
        n_actions=lambda wildcards: INHAND["data"][
            "actions_per_episode" if wildcards.split == "train" else "test_actions"
        ],
    script:
        "../scripts/inhand_simulate.py"


rule inhand_validate:
    """One in-hand validation candidate: fit on train, score on validation."""
    input:
        train=INHAND_TRAIN,
        validation=inhand_experiment.split_data(INHAND)["validation"],
    output:
        scores=f"results/inhand/validation/{INHAND_SPACES['validation'].wildcard_pattern}/scores.csv",
        params=f"results/inhand/validation/{INHAND_SPACES['validation'].wildcard_pattern}/params.json",
    log:
        f"results/logs/inhand_validate/{INHAND_SPACES['validation'].wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/inhand_validate/{INHAND_SPACES['validation'].wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("inhand_validate"),
    params:
        point=INHAND_SPACES["validation"].instance,
        model=INHAND["model"],
        space=inhand_experiment.filtering_space(INHAND),
    script:
        "../scripts/inhand_validate.py"


rule inhand_fit:
    """One in-hand sweep point's TPSR with its values chosen on validation, fitted and saved."""
    input:
        train=INHAND_TRAIN,
        selection="results/tables/inhand_selection.csv",
    output:
        model=INHAND_MODEL,
        sidecar=f"results/models/inhand/{INHAND_SPACE.wildcard_pattern}/model.json",
    log:
        f"results/logs/inhand_fit/{INHAND_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/inhand_fit/{INHAND_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("inhand_fit"),
    params:
        point=INHAND_SPACE.instance,
        model=INHAND["model"],
        space=INHAND["space"],
        tune=INHAND.get("tune", {}),
    script:
        "../scripts/inhand_fit.py"


rule inhand_plan_validate:
    """One in-hand plan candidate: closed loops in the validation worlds."""
    input:
        train=INHAND_TRAIN,
        selection="results/tables/inhand_selection.csv",
        # the point's TPSR: the plan settings shape only its B-space
        model=lambda wildcards: inhand_model_file(
            {**dict(wildcards.items()), "variant": SELECTED_VARIANT}
        ),
    output:
        scores=f"results/inhand/plan_validation/{INHAND_SPACES['plan'].wildcard_pattern}/scores.csv",
        params=f"results/inhand/plan_validation/{INHAND_SPACES['plan'].wildcard_pattern}/params.json",
    log:
        f"results/logs/inhand_plan_validate/{INHAND_SPACES['plan'].wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/inhand_plan_validate/{INHAND_SPACES['plan'].wildcard_pattern}.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    threads: 1
    resources:
        **get_resources("inhand_plan_validate"),
    params:
        point=INHAND_SPACES["plan"].instance,
        model=INHAND["model"],
        space=INHAND["space"],
        world=INHAND["world"],
        tune=INHAND.get("tune", {}),
        world_seed=inhand_experiment.splits(INHAND)["validation closed loop"][0],
        n_worlds=inhand_experiment.splits(INHAND)["validation closed loop"][1],
        goals_max_steps=INHAND["goals_max_steps"],
    script:
        "../scripts/inhand_plan_validate.py"


rule inhand_plan_select:
    """In-hand plan settings with the most goals in the validation closed loops."""
    input:
        point_files("inhand/plan_validation", "scores.csv", INHAND_SPACES["plan"]),
    output:
        selection=report(
            "results/tables/inhand_plan_selection.csv",
            caption="../report/inhand_plan_selection.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Selection",
            labels={"experiment": "inhand", "table": "plan selection"},
        ),
        selection_md="results/tables/inhand_plan_selection.md",
    log:
        "results/logs/inhand_plan_select.log",
    # cheap: runs on the submitting host, not as a cluster job
    localrule: True
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        tuned=list(INHAND_PLAN_TUNE),
    script:
        "../scripts/inhand_plan_select.py"


rule inhand_point:
    """One in-hand sweep point on test: filtering error and closed-loop goals."""
    input:
        model=INHAND_MODEL,
        train=INHAND_TRAIN,
        test=inhand_experiment.split_data(INHAND)["test"],
        selection="results/tables/inhand_selection.csv",
        # a size without closed loops has no plan choice (and need not wait for it)
        plan_selection=lambda wildcards: (
            ["results/tables/inhand_plan_selection.csv"]
            if inhand_experiment.is_closed_loop(INHAND, wildcards.n_windows)
            else []
        ),
    output:
        filtering=report(
            f"results/inhand/{INHAND_SPACE.wildcard_pattern}/filtering.csv",
            caption="../report/inhand_point.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Sweep points",
            labels=point_labels(INHAND_SPACE),
        ),
        filtering_steps=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/filtering_steps.csv",
        goals=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/goals.csv",
        executions=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/executions.csv",
        space=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/space.npz",
        space_sidecar=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/space.json",
        params=f"results/inhand/{INHAND_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/inhand_point/{INHAND_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/inhand_point/{INHAND_SPACE.wildcard_pattern}.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    threads: 1
    resources:
        **get_resources("inhand_point"),
    params:
        point=INHAND_SPACE.instance,
        model=INHAND["model"],
        space=INHAND["space"],
        world=INHAND["world"],
        tune=INHAND.get("tune", {}),
        plan_tune=INHAND_PLAN_TUNE,
        world_seed=lambda wildcards: inhand_experiment.loop_world_seed(
            INHAND, wildcards.seed
        ),
        test_loops=INHAND["data"].get("test_loops", 1),
        closed_loop=lambda wildcards: inhand_experiment.is_closed_loop(
            INHAND, wildcards.n_windows
        ),
        policies=lambda wildcards: inhand_experiment.point_policies(
            INHAND, wildcards.variant, wildcards.n_windows
        ),
        goals_max_steps=INHAND["goals_max_steps"],
    script:
        "../scripts/inhand_point.py"


rule inhand_tables:
    """In-hand filtering and goal tables with 95% intervals over seeds."""
    input:
        filtering=point_files("inhand", "filtering.csv", INHAND_SPACE),
        goals=point_files("inhand", "goals.csv", INHAND_SPACES["closed_loop"]),
    output:
        filtering=report(
            "results/tables/inhand_filtering.csv",
            caption="../report/inhand_tables.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Filtering and goals",
            labels=sweep_labels(INHAND_SPACE),
        ),
        filtering_summary="results/tables/inhand_filtering_summary.csv",
        filtering_md="results/tables/inhand_filtering.md",
        goals=report(
            "results/tables/inhand_goals.csv",
            caption="../report/inhand_tables.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Filtering and goals",
            labels=sweep_labels(INHAND_SPACE),
        ),
        goals_summary="results/tables/inhand_goals_summary.csv",
        goals_md="results/tables/inhand_goals.md",
    log:
        "results/logs/inhand_tables.log",
    # cheap: runs on the submitting host, not as a cluster job
    localrule: True
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        max_steps=INHAND["goals_max_steps"],
    script:
        "../scripts/inhand_tables.py"


rule inhand_fig2c:
    """Paper 000 Fig. 2(c): RBF and string-kernel feature vectors of training windows."""
    input:
        train=INHAND_TRAIN,
        # the figure point's TPSR of each feature kind
        models=point_files("models/inhand", "model.npz", INHAND_SPACES["figure"]),
    output:
        figure=report(
            "results/figures/inhand_fig2c_features.png",
            caption="../report/inhand_fig2c.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Fig. 2(c)",
            labels=sweep_labels(INHAND_SPACES["figure"]),
        ),
    log:
        "results/logs/inhand_fig2c.log",
    benchmark:
        "results/benchmarks/inhand_fig2c.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        kinds=list(INHAND_SPACES["figure"].dataframe["features"]),
        n_windows=INHAND["figures"]["n_windows"],
        seed=INHAND["figures"]["seed"],
    script:
        "../scripts/inhand_fig2c.py"


rule inhand_fig3_fig5:
    """Paper 000 Figs. 3 and 5: the belief space and its value functions."""
    input:
        spaces=point_files("inhand", "space.npz", INHAND_SPACES["figure"]),
    output:
        fig3=report(
            "results/figures/inhand_fig3_bspace.png",
            caption="../report/inhand_fig3.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Fig. 3",
            labels=sweep_labels(INHAND_SPACES["figure"]),
        ),
        fig5=report(
            "results/figures/inhand_fig5_values.png",
            caption="../report/inhand_fig5.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Fig. 5",
            labels=sweep_labels(INHAND_SPACES["figure"]),
        ),
    log:
        "results/logs/inhand_fig3_fig5.log",
    # cheap: runs on the submitting host, not as a cluster job
    localrule: True
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        features=INHAND["features"],
    script:
        "../scripts/inhand_fig3_fig5.py"


rule inhand_fig4:
    """Paper 000 Fig. 4: labels of the filtered states and the closed-loop goals."""
    input:
        filtering_steps=point_files(
            "inhand", "filtering_steps.csv", INHAND_SPACES["figure"]
        ),
        executions=point_files("inhand", "executions.csv", INHAND_SPACES["figure"]),
    output:
        figure=report(
            "results/figures/inhand_fig4_filtering.png",
            caption="../report/inhand_fig4.rst",
            category=inhand_experiment.DECLARATION.category,
            subcategory="Fig. 4",
            labels=sweep_labels(INHAND_SPACES["figure"]),
        ),
    log:
        "results/logs/inhand_fig4.log",
    # cheap: runs on the submitting host, not as a cluster job
    localrule: True
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        features=INHAND["features"],
    script:
        "../scripts/inhand_fig4.py"
