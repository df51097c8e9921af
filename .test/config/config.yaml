# The tiny config: every experiment, model and world of the workflow at the smallest sizes that
# still exercise each path (tests/tiny_workflow.py; CI's end-to-end runs). Run it with
#   snakemake --cores 2 --configfile .test/config/config.yaml
arcube:
  n_objects: [10, 12]
  planners: [greedy_mi, random]
  seeds: [0]
  trials: 3
  detection_noise: 0.05
  entropy_threshold: 0.05
  max_actions: 20
  lookahead_depth: 2
  fig5: {n_objects: 10, planner: greedy_mi, seed: 0, trial: 0}
  fig7: {n_objects: 10, trials: 2}
  bench: {n_objects: 10, beliefs: 3, reference_beliefs: 1, lookahead_trials: 1}
compare:
  worlds: [tiger, inhand, wam]
  models: [tpsr_string, tpsr_rbf, tpsr_indicator, hsepsr, kernel_regression, nn, ngram, iohmm, memoryless,
    exact, counted]
  seeds: [0]
  tune:
    rank: [2, 3]
    indicator_lengths: [window, all]
    window: [2]
    hsepsr_rank: [20, 30]
    observation_ridge: [0.001]
    bandwidth_scale: [1.0]
    n_neighbors: [1, 3]
    order: [1, 2]
    smoothing: [0.5]
    n_states: [known, 3]
  knn: {k: 2, n_queries: 50}
  pomdp:
    train_sizes: [300, 600]
    data: {seed: 40, validation_seed: 50, test_seed: 60, validation_steps: 100, test_steps: 100}
    segment_steps: 50
    model: {window: 2, n_centers: 30, test_length: 1}
  inhand:
    train_sizes: [40]
    segment_steps: 6
    model: {window: 3, n_centers: 12, n_symbols: 4, n_observation_centers: 4}
  wam:
    train_sizes: [100]
    segment_steps: 10
    max_segments: 3
    model: {window: 2, n_centers: 12, n_symbols: 4, n_observation_centers: 4, action_symbols: 4, observation_components: 5}
inhand:
  world: {}
  data: {seed: 5, validation_seed: 1005, test_seed: 2005, train_chunks: 1, episodes_per_chunk: 2,
    actions_per_episode: 20, validation_sequences: 1, validation_loops: 1, test_sequences: 2, test_actions: 8,
    test_loops: 2}
  features: [rbf, string]
  ranks: [3]
  n_windows: [20, 28]
  closed_loop_windows: [28]  # 20 windows: filtering only
  seeds: [0]
  model: {window: 3, n_centers: 12, n_symbols: 4, n_observation_centers: 4, decay: 0.5, subsequence_length: 2}
  tune:
    observation_bandwidth: [2.5, median]
  paper_rules: [observation_bandwidth, all]
  policies: [averaged, paper, informative, random, oracle]
  plan_tune:
    n_neighbors: [3, 4]
    learn_transitions: [false, true]
  space: {uncertainty_threshold: 20.0, transition_label_gap: 20.0, policy_neighbors: 4, discount: 0.9,
    min_steps: 2, max_steps: 5}
  goals_max_steps: 2
  figures: {rank: 3, n_windows: 28, seed: 0}
  bench:
    actions: 2
    goals_max_steps: 1
    time_steps: [0.004, 0.005]
    fidelity_actions: 2
srl:
  seeds: [0]
  k: 2
  n_neighbors: 4
  max_fit_samples: 200
  inhand: {features: string, n_components: 3}
  wam: {n_components: 3, rank: 20}
wam:
  world: {image_width: 16, image_height: 12}
  data: {seed: 7, validation_seed: 1007, test_seed: 2007, chunk_frames: 60, train_chunks: 2, validation_chunks: 1,
    test_chunks: 1}
  methods: [hsepsr, kernel_regression, nn]
  train_sizes: [100]
  ranks: [20]
  seeds: [0]
  model: {ridge: 0.001, bandwidth: median, test_length: 1}
  tune:
    observation_ridge: [0.001, 1.0e-06]
  paper_rules: [observation_ridge]
  evaluation: {seed: 0, n_starts: 3, filter_steps: 10, burn_in: 10, predict_steps: 10}
  figures:
    train_size: 100
    rank: 20
    seed: 0
    encoder_joint: 4
    fig4_steps: [5, 30]
    image_steps: [1, 2, 4, 8]
  bench: {hsepsr_frames: 400, hsepsr_small_frames: 300, hsepsr_dense_frames: 300, hsepsr_rank: 20,
    hsepsr_steps: 5, hsepsr_starts: 3, hsepsr_batch_steps: 3, wam_frames: 3}
