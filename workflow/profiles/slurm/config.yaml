# SLURM clusters: pip install -e ".[cluster]" (snakemake-executor-plugin-slurm), then
#   snakemake --workflow-profile workflow/profiles/slurm --configfile config/paper.yaml
# Adjust partition/account to your site. Each job gets the cpus its rule declares in threads.
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_partition: "cpu"
  runtime: 60
  mem_mb: 4000
set-resources:
  arcube_trials:
    runtime: 120
