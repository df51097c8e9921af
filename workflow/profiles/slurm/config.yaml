# SLURM clusters: pip install -e ".[cluster]" (snakemake-executor-plugin-slurm), then
#   SBATCH_PARTITION=cpu SBATCH_ACCOUNT=my-lab \
#   snakemake --workflow-profile workflow/profiles/slurm --configfile config/paper.yaml
# Partition and account are sbatch's own environment variables, passed on as the jobs'
# slurm_partition and slurm_account (without this the plugin would override them with the
# cluster's default partition and a guessed account); an unset one is left to the plugin.
# Per-rule mem_mb and runtime come from the config's `resources` section (config/README.md);
# cpus_per_task is each rule's threads.
__use_yte__: true
__definitions__:
  - import os
executor: slurm
jobs: 50
# the benchmark rules take every core (threads: workflow.cores), so the total must be set
cores: 4
latency-wait: 60
rerun-incomplete: true
# a job killed for its memory or time gets attempt x both on its next attempt (get_resources)
retries: 1
default-resources:
  # repr: Snakemake evaluates a resource as Python, where a partition named `all` is a function
  ?if "SBATCH_PARTITION" in os.environ:
    slurm_partition: ?repr(os.environ["SBATCH_PARTITION"])
  ?if "SBATCH_ACCOUNT" in os.environ:
    slurm_account: ?repr(os.environ["SBATCH_ACCOUNT"])
