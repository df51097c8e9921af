# Performance benchmarks (benchmarks/), each beside a plain reference in the same run: each
# rule names its module (params.benchmark) and the keyword arguments of its `run`
# (params.options), which scripts/bench.py calls.
from psrcore.experiments.inhand import shown_features

BENCH_TARGETS = [
    "results/bench/arcube_planner.json",
    "results/bench/tpsr.json",
    "results/bench/inhand.json",
    "results/bench/hsepsr.json",
    "results/bench/wam.json",
]


# not in `rule all` (each of its two runs builds `rule all`): `snakemake bench` or its file
CORES_BENCH_TARGET = "results/bench/cores.json"


# it runs the workflow itself, on this host
localrules:
    bench_cores,


rule bench:
    """Every performance benchmark (benchmarks/), JSON in results/bench/."""
    input:
        BENCH_TARGETS,
        CORES_BENCH_TARGET,


rule bench_arcube:
    """Benchmark: greedy MI and lookahead action selection beside today's code."""
    output:
        "results/bench/arcube_planner.json",
    log:
        "results/logs/bench_arcube.log",
    benchmark:
        "results/benchmarks/bench_arcube.tsv"
    conda:
        "../envs/psrcore.yaml"
    # all the cores: nothing else runs beside the timed code
    threads: workflow.cores
    resources:
        **get_resources("bench_arcube"),
    params:
        benchmark="bench_arcube_planner",
        options={
            "n_objects": ARCUBE["bench"]["n_objects"],
            "beliefs": ARCUBE["bench"]["beliefs"],
            "reference_beliefs": ARCUBE["bench"]["reference_beliefs"],
            "lookahead_trials": ARCUBE["bench"]["lookahead_trials"],
            "entropy_threshold": ARCUBE["entropy_threshold"],
            "detection_noise": ARCUBE["detection_noise"],
            "threads": workflow.cores,
        },
    script:
        "../scripts/bench.py"


rule bench_tpsr:
    """Benchmark: TPSR string-kernel features, fit and filter update."""
    output:
        "results/bench/tpsr.json",
    log:
        "results/logs/bench_tpsr.log",
    benchmark:
        "results/benchmarks/bench_tpsr.tsv"
    conda:
        "../envs/psrcore.yaml"
    # all the cores: nothing else runs beside the timed code
    threads: workflow.cores
    resources:
        **get_resources("bench_tpsr"),
    params:
        benchmark="bench_tpsr",
        options={
            "threads": workflow.cores,
        },
    script:
        "../scripts/bench.py"


rule bench_inhand:
    """Benchmark: seconds per push of the Drake in-hand world and of its closed loops."""
    input:
        train=INHAND_TRAIN,
        selection="results/tables/inhand_selection.csv",
        plan_selection="results/tables/inhand_plan_selection.csv",
        fitted=inhand_model_file(
            {
                "features": shown_features(INHAND["features"]),
                **{k: INHAND["figures"][k] for k in ("rank", "n_windows", "seed")},
                "variant": SELECTED_VARIANT,
            }
        ),
    output:
        "results/bench/inhand.json",
    log:
        "results/logs/bench_inhand.log",
    benchmark:
        "results/benchmarks/bench_inhand.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    # one core for the simulation, as the target says; nothing else runs beside it
    threads: workflow.cores
    resources:
        **get_resources("bench_inhand"),
    params:
        benchmark="bench_inhand",
        options=lambda wildcards, input: {
            "n_actions": INHAND["bench"]["actions"],
            "train": [str(path) for path in input.train],
            "selection": str(input.selection),
            "plan_selection": str(input.plan_selection),
            "fitted": str(input.fitted),
            "point": {
                "features": shown_features(INHAND["features"]),
                **{k: INHAND["figures"][k] for k in ("rank", "n_windows", "seed")},
            },
            "model": INHAND["model"],
            "space": INHAND["space"],
            "tune": INHAND.get("tune", {}),
            "plan_tune": INHAND_PLAN_TUNE,
            "policies": INHAND["policies"],
            "goals_max_steps": INHAND["bench"]["goals_max_steps"],
            # the config's optional settings where it has them, else the benchmark's defaults
            **{
                key: value
                for key, value in INHAND["bench"].items()
                if key in ("time_steps", "fidelity_actions")
            },
        },
    script:
        "../scripts/bench.py"


rule bench_hsepsr:
    """Benchmark: HSE-PSR fit, filter steps and peak memory at scale."""
    output:
        "results/bench/hsepsr.json",
    log:
        "results/logs/bench_hsepsr.log",
    benchmark:
        "results/benchmarks/bench_hsepsr.tsv"
    conda:
        "../envs/psrcore.yaml"
    # all the cores: nothing else runs beside the timed code
    threads: workflow.cores
    resources:
        **get_resources("bench_hsepsr"),
    params:
        benchmark="bench_hsepsr",
        options={
            "frames": WAM["bench"]["hsepsr_frames"],
            "small_frames": WAM["bench"]["hsepsr_small_frames"],
            "dense_frames": WAM["bench"]["hsepsr_dense_frames"],
            "rank": WAM["bench"]["hsepsr_rank"],
            "steps": WAM["bench"]["hsepsr_steps"],
            "dense_steps": WAM["bench"]["hsepsr_steps"],
            "starts": WAM["bench"]["hsepsr_starts"],
            "batch_steps": WAM["bench"]["hsepsr_batch_steps"],
            "threads": workflow.cores,
        },
    script:
        "../scripts/bench.py"


rule bench_wam:
    """Benchmark: frames per second of the Drake arm and depth camera."""
    output:
        "results/bench/wam.json",
    log:
        "results/logs/bench_wam.log",
    benchmark:
        "results/benchmarks/bench_wam.tsv"
    conda:
        "../../envs_drake/environment.yaml"
    # one core for the simulation; nothing else runs beside it
    threads: workflow.cores
    resources:
        **get_resources("bench_wam"),
    params:
        benchmark="bench_wam",
        options={
            "n_frames": WAM["bench"]["wam_frames"],
            "seed": WAM_DATA["seed"],
        },
    script:
        "../scripts/bench.py"


rule bench_cores:
    """Benchmark: wall time of this run's config with --cores 1 and --cores 2, the speed-up."""
    output:
        CORES_BENCH_TARGET,
    log:
        "results/logs/bench_cores.log",
    benchmark:
        "results/benchmarks/bench_cores.tsv"
    conda:
        "../envs/psrcore.yaml"
    # all the cores: the two runs in temporary copies take them, one run after the other
    threads: workflow.cores
    resources:
        **get_resources("bench_cores"),
    params:
        benchmark="bench_cores",
        options={
            "cores": [1, workflow.cores],
            # the runs get this run's config: its --configfile files and --config values
            "configfile": [str(path) for path in workflow.config_settings.configfiles],
            "config": list(workflow.config_settings.config_args),
        },
    script:
        "../scripts/bench.py"
