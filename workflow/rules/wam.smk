# Paper 001: HSE-PSR of the arm + depth camera world (envs_drake/wam.py), Figs. 3A-6.
# Splits: training, validation and held-out chunks from disjoint world seeds; the tuned
# values are chosen on validation start points (rule wam_validate, then select).
from psrcore.experiments import wam as wam_experiment
from psrcore.experiments.wam import DECLARATION as WAM_DECLARATION

WAM = config["wam"]
WAM_DATA = WAM["data"]
check_world("wam.world", "envs_drake.wam_params:WamParams", WAM["world"])
WAM_SWEEP = wam_experiment.sweep(config)
WAM_SPACE, WAM_VALIDATION_SPACE = space(WAM_SWEEP.test), space(WAM_SWEEP.validation)
# the fitted model (rule wam_fit) of a point of WAM_SPACE; wam_model_file: of a point dict
WAM_MODEL = f"results/models/wam/{WAM_SPACE.wildcard_pattern}/model.npz"
wam_model_file = lambda point: WAM_MODEL.format(**point)
# split -> (world seed, number of chunks), and its data files
WAM_SPLITS = wam_experiment.splits(WAM)
WAM_FILES = {s: split_files("wam", s, n) for s, (_, n) in WAM_SPLITS.items()}
# targets: the declaration's
register_experiment(WAM_DECLARATION, WAM_SPACE, None, WAM_VALIDATION_SPACE, WAM_FILES)


wildcard_constraints:
    method="|".join(WAM_DECLARATION.methods),
    train_size=r"\d+",


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    wam_tables,
    wam_fig3a,
    wam_fig4_fig5cd,
    wam_fig5ab_fig6,


rule wam:
    """Paper 001: arm HSE-PSR tables, selection and Figs. 3A-6."""
    input:
        EXPERIMENTS["wam"]["targets"],


rule wam_simulate:
    """One arm data chunk: Drake motor babbling with depth images."""
    output:
        chunk="results/wam/data/{split}~{index}.npz",
        sidecar="results/wam/data/{split}~{index}.json",
    log:
        "results/logs/wam_simulate/{split}~{index}.log",
    benchmark:
        "results/benchmarks/wam_simulate/{split}~{index}.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    threads: 1
    resources:
        **get_resources("wam_simulate"),
    params:
        world=WAM["world"],
        seed=lambda wildcards: WAM_SPLITS[wildcards.split][0],
        start_frame=lambda wildcards: int(wildcards.index) * WAM_DATA["chunk_frames"],
        n_frames=WAM_DATA["chunk_frames"],
    script:
        "../scripts/wam_simulate.py"


rule wam_validate:
    """One arm validation candidate: fit on train, score on validation."""
    input:
        train=WAM_FILES["train"],
        validation=WAM_FILES["validation"],
    output:
        scores=f"results/wam/validation/{WAM_VALIDATION_SPACE.wildcard_pattern}/scores.csv",
        params=f"results/wam/validation/{WAM_VALIDATION_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/wam_validate/{WAM_VALIDATION_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/wam_validate/{WAM_VALIDATION_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    # one core: all start points are filtered at once (psrcore.hsepsr batched forms) on the
    # job's one BLAS thread while another job takes the second core; at paper scale a test
    # point took 306 s with the per-start loop and 98 s batched (57 s CPU, load 9)
    threads: 1
    resources:
        **get_resources("wam_validate"),
    params:
        point=WAM_VALIDATION_SPACE.instance,
        model=WAM["model"],
        evaluation=WAM["evaluation"],
    script:
        "../scripts/wam_validate.py"


rule wam_fit:
    """One arm sweep point's method with its values chosen on validation, fitted and saved."""
    input:
        train=WAM_FILES["train"],
        selection="results/tables/wam_selection.csv",
    output:
        model=WAM_MODEL,
        sidecar=f"results/models/wam/{WAM_SPACE.wildcard_pattern}/model.json",
    log:
        f"results/logs/wam_fit/{WAM_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/wam_fit/{WAM_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    # one thread, as wam_validate
    threads: 1
    resources:
        **get_resources("wam_fit"),
    params:
        point=WAM_SPACE.instance,
        model=WAM["model"],
        tune=WAM.get("tune", {}),
    script:
        "../scripts/wam_fit.py"


rule wam_point:
    """One arm sweep point on test: its fitted model's filtering and prediction errors."""
    input:
        model=WAM_MODEL,
        test=WAM_FILES["test"],
    output:
        steps=f"results/wam/{WAM_SPACE.wildcard_pattern}/steps.csv",
        metrics=report(
            f"results/wam/{WAM_SPACE.wildcard_pattern}/metrics.csv",
            caption="../report/wam_point.rst",
            category=WAM_DECLARATION.category,
            subcategory="Sweep points",
            labels=point_labels(WAM_SPACE),
        ),
        params=f"results/wam/{WAM_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/wam_point/{WAM_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/wam_point/{WAM_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    # one thread, as wam_validate
    threads: 1
    resources:
        **get_resources("wam_point"),
    params:
        point=WAM_SPACE.instance,
        evaluation=WAM["evaluation"],
    script:
        "../scripts/wam_point.py"


rule wam_images:
    """Predicted depth images of the figure point for Figs. 4 and 5C-D."""
    input:
        model=wam_model_file(wam_experiment.figure_point(WAM)),
        test=WAM_FILES["test"],
    output:
        images="results/wam/figure_images.npz",
        sidecar="results/wam/figure_images.json",
    log:
        "results/logs/wam_images.log",
    benchmark:
        "results/benchmarks/wam_images.tsv"
    conda:
        "../envs/psrcore.yaml"
    # one thread, as wam_validate
    threads: 1
    resources:
        **get_resources("wam_images"),
    params:
        point=wam_experiment.figure_point(WAM),
        evaluation=WAM["evaluation"],
        image_steps=WAM["figures"]["image_steps"],
        fig4_steps=WAM["figures"]["fig4_steps"],
    script:
        "../scripts/wam_images.py"


rule wam_tables:
    """Arm error tables with 95% intervals over start points and seeds."""
    input:
        steps=point_files("wam", "steps.csv", WAM_SPACE),
        metrics=point_files("wam", "metrics.csv", WAM_SPACE),
    output:
        errors=report(
            "results/tables/wam_errors.csv",
            caption="../report/wam_tables.rst",
            category=WAM_DECLARATION.category,
            subcategory="Tables",
            labels={**sweep_labels(WAM_SPACE), "table": "errors"},
        ),
        summary=report(
            "results/tables/wam_summary.csv",
            caption="../report/wam_tables.rst",
            category=WAM_DECLARATION.category,
            subcategory="Tables",
            labels={**sweep_labels(WAM_SPACE), "table": "summary"},
        ),
        summary_md="results/tables/wam_summary.md",
        steps="results/tables/wam_steps.csv",
    log:
        "results/logs/wam_tables.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/wam_tables.py"


rule wam_fig3a:
    """Paper 001 Fig. 3A: motor-encoder error against the cable torque of one joint."""
    input:
        chunks=WAM_FILES["train"],
    output:
        figure=report(
            "results/figures/wam_fig3a_encoder.png",
            caption="../report/wam_fig3a.rst",
            category=WAM_DECLARATION.category,
            subcategory="Fig. 3A",
            labels={"data": "train", "joint": str(WAM["figures"]["encoder_joint"])},
        ),
    log:
        "results/logs/wam_fig3a.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        joint=WAM["figures"]["encoder_joint"],
    script:
        "../scripts/wam_fig3a.py"


rule wam_fig4_fig5cd:
    """Paper 001 Figs. 4, 5C and 5D: predicted against true depth images."""
    input:
        images="results/wam/figure_images.npz",
    output:
        fig4=report(
            "results/figures/wam_fig4_images.png",
            caption="../report/wam_fig4.rst",
            category=WAM_DECLARATION.category,
            subcategory="Fig. 4",
            labels=sweep_labels(space(WAM_SWEEP.named["figure"])),
        ),
        fig5cd=report(
            "results/figures/wam_fig5cd_images.png",
            caption="../report/wam_fig5cd.rst",
            category=WAM_DECLARATION.category,
            subcategory="Figs. 5C, 5D",
            labels=sweep_labels(space(WAM_SWEEP.named["figure"])),
        ),
    log:
        "results/logs/wam_fig4_fig5cd.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/wam_fig4_fig5cd.py"


rule wam_fig5ab_fig6:
    """Paper 001 Figs. 5A, 5B and 6: error per step and one-step errors."""
    input:
        steps="results/tables/wam_steps.csv",
        summary="results/tables/wam_summary.csv",
    output:
        fig5ab=report(
            "results/figures/wam_fig5ab_mse.png",
            caption="../report/wam_fig5ab.rst",
            category=WAM_DECLARATION.category,
            subcategory="Figs. 5A, 5B",
            labels=sweep_labels(
                WAM_SPACE,
                train_size=WAM["figures"]["train_size"],
                rank=WAM["figures"]["rank"],
            ),
        ),
        fig6=report(
            "results/figures/wam_fig6_one_step.png",
            caption="../report/wam_fig6.rst",
            category=WAM_DECLARATION.category,
            subcategory="Fig. 6",
            labels=sweep_labels(
                WAM_SPACE,
                train_size=WAM["figures"]["train_size"],
                rank=WAM["figures"]["rank"],
            ),
        ),
    log:
        "results/logs/wam_fig5ab_fig6.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        train_size=WAM["figures"]["train_size"],
        rank=WAM["figures"]["rank"],
    script:
        "../scripts/wam_fig5ab_fig6.py"
