# Default configuration: every experiment at small scale, a few minutes on 2 cores.
# Paper scale: snakemake --cores 2 --configfile config/paper.yaml
# Every key is documented in config/README.md and checked against
# workflow/schemas/config.schema.yaml before any job runs.

arcube:
  n_objects: [10, 100]
  planners: [greedy_mi, lookahead_mi, random]
  seeds: [0, 1]
  trials: 10
  detection_noise: 0.05
  entropy_threshold: 0.01
  max_actions: 30
  lookahead_depth: 2
  fig5:
    n_objects: 10
    planner: greedy_mi
    seed: 0
    trial: 0
  fig7:
    n_objects: 100
    trials: 5
  bench:
    n_objects: 1000
    beliefs: 20
    reference_beliefs: 3
