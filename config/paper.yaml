# Paper scale (paper 003, Fig. 8: 10, 100 and 1000 objects, 20 trials each).
# Five seeds x 20 trials = 100 trials per size and planner, for confidence intervals.

arcube:
  n_objects: [10, 100, 1000]
  planners: [greedy_mi, lookahead_mi, random]
  seeds: [0, 1, 2, 3, 4]
  trials: 20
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
    beliefs: 50
    reference_beliefs: 5
