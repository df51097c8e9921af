# Cluster deployment: resources per rule (config `resources`, read by workflow/profiles/slurm)
# and the project folder that the conda environments install (--sdm conda).
import os
from pathlib import Path

# Snakemake copies each environment file to <conda prefix>/<hash>.yaml and conda runs its pip
# section from there, so a relative `-e ..` would point into the conda prefix: the files
# (workflow/envs/psrcore.yaml, envs_drake/environment.yaml) install `-e ${PSR_WORKBENCH_ROOT}`,
# which pip expands from this process's environment, inherited by `conda env create`.
os.environ.setdefault(
    "PSR_WORKBENCH_ROOT",
    str(Path(workflow.current_basedir.get_path_or_uri(secret_free=True)).parents[1]),
)  # the project that holds workflow/rules/ (and pyproject.toml)


def get_resources(rule_name):
    """Resources of ``rule_name``: config resources.<rule>, else ``default``.

    A retried job (the SLURM profile's ``retries``) asks for ``attempt`` times the memory and
    run time, so a job killed for either gets more on its next attempt; cpus follow threads.
    """
    table = config["resources"]
    chosen = {**table["default"], **table.get(rule_name, {})}
    return {
        "mem_mb": lambda wildcards, attempt: chosen["mem_mb"] * attempt,
        "runtime": lambda wildcards, attempt: chosen["runtime"] * attempt,
        "cpus_per_task": lambda wildcards, threads: threads,
    }


def check_resource_keys(rule_names):
    """Every key of config ``resources`` but ``default`` must be the name of a rule."""
    rule_names = sorted(rule_names)
    for key in config["resources"]:
        if key != "default" and key not in rule_names:
            raise ValueError(
                f"config key resources.{key} is not a rule name; the rules are"
                f" {', '.join(rule_names)}"
            )
