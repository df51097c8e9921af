# Paper scale (paper 003, Fig. 8: 10, 100 and 1000 objects, 20 trials each).
# Five seeds x 20 trials = 100 trials per size and planner, for confidence intervals.

arcube:
  n_objects: [10, 100, 1000]
  planners: [greedy_mi, lookahead_mi, random]
  seeds: [5, 6, 7, 8, 9]  # fresh at the protocol's freeze (config/README.md); were 0-4
  trials: 20
  detection_noise: 0.05
  entropy_threshold: 0.01
  max_actions: 30
  lookahead_depth: 2
  fig5:
    n_objects: 10
    planner: greedy_mi
    seed: 5
    trial: 0
  fig7:
    n_objects: 100
    trials: 5
  bench:
    n_objects: 1000
    beliefs: 50
    reference_beliefs: 5
    lookahead_trials: 3

# Paper 000: 1312 training windows of length 10, 342 kernel centres, rank 5, 12 observation
# symbols; 24 held-out sequences (paper: 4, too few: the error then depends on which angles
# those 4 visit) and 5 seeds for intervals. Each seed draws its training episodes from a pool
# of 16 chunks x 8 episodes (2,688 windows) in its own order: 1312 windows are 49% of it.
inhand:
  world: {}
  data:
    seed: 100            # training chunk i: seed + i
    validation_seed: 30100  # validation sequence i: validation_seed + i
    test_seed: 50100     # test sequence i: test_seed + i; closed loop of seed s: + 10000 + s
    train_chunks: 16     # the pool every seed draws from (psrcore.data.data_seed_order)
    episodes_per_chunk: 8
    actions_per_episode: 30
    validation_sequences: 24
    validation_loops: 4     # closed loops per plan candidate; world i: validation_seed + 10000 + i
    test_sequences: 24
    test_actions: 30
    test_loops: 4           # closed loops per test point and policy: 5 seeds x 4 = 20 per policy
  features: [rbf, string]
  ranks: [5]
  n_windows: [656, 1312]
  closed_loop_windows: [1312]  # paper 000 §V-C: the closed loop of the 1312-window model only
  seeds: [0, 1, 2, 3, 4]
  model:
    window: 5
    n_centers: 342
    n_symbols: 12
    n_observation_centers: 12
    decay: 0.5
    subsequence_length: 3
  # chosen on the validation sequences per (features, rank, n_windows, seed)
  tune:
    observation_bandwidth: [1.0, 2.5, 5.0, 10.0, median]
  # departures from paper 000 whose paper value also runs on test (rule paper_<name>)
  paper_rules: [observation_bandwidth, transition_label_gap, learn_transitions, all]
  # the closed loop's action rules (the paper's is "paper"); each runs on the selected variant,
  # the paper-rule variants run the first
  policies: [averaged, paper, informative, random, oracle]
  # chosen by closed loops (the informative policy) in the validation worlds, after tune,
  # per (features, rank, n_windows) over the seeds; the paper leaves N(b)'s size open
  plan_tune:
    n_neighbors: [10, 30]
    learn_transitions: [false, true]   # true: the closed loop's pushes join the pooled transitions
  space:
    uncertainty_threshold: 20.0
    transition_label_gap: 20.0
    policy_neighbors: 10
    discount: 0.9
    min_steps: 2
    max_steps: 10
  goals_max_steps: 20
  figures:
    rank: 5
    n_windows: 1312
    seed: 0
  bench:
    actions: 10
    goals_max_steps: 5   # per goal in the timed closed loops
    time_steps: [0.001, 0.002, 0.003]   # today's 2 ms beside a 1 ms world and 3 ms
    fidelity_actions: 60

srl:
  seeds: [0, 1, 2]  # data seeds: each is a seed of inhand, wam and compare
  k: 5
  n_neighbors: 10
  max_fit_samples: 5000
  inhand:
    features: string
    n_components: 5
  wam:
    n_components: 7
    rank: 1000
# Cluster resources at paper scale (MB, minutes; see config/README.md).
resources:
  default: {mem_mb: 4000, runtime: 60}
  arcube_trials: {mem_mb: 4000, runtime: 120}
  inhand_simulate: {mem_mb: 4000, runtime: 240}
  inhand_point: {mem_mb: 8000, runtime: 240}
  bench_arcube: {mem_mb: 8000, runtime: 60}
  bench_tpsr: {mem_mb: 8000, runtime: 60}
  bench_inhand: {mem_mb: 8000, runtime: 60}
  bench_hsepsr: {mem_mb: 8000, runtime: 60}
  bench_wam: {mem_mb: 8000, runtime: 60}
  wam_simulate: {mem_mb: 3000, runtime: 60}
  wam_point: {mem_mb: 12000, runtime: 240}
  wam_images: {mem_mb: 12000, runtime: 240}
  srl_represent: {mem_mb: 12000, runtime: 60}

# Paper 001, §V-VI: 30,000 training frames, 2,000 held out, rank 1000, 1-step tests; 3 seeds x
# 100 start points = 300 trials (paper: 1000) for intervals. Each seed takes its 30 chunks of
# 1000 frames from a pool of 60 in its own order.
wam:
  world: {}
  data:
    seed: 300            # world seeds of the training, validation and held-out chunks
    validation_seed: 20300
    test_seed: 50300
    chunk_frames: 1000
    train_chunks: 60     # the pool every seed draws from (psrcore.data.data_seed_order)
    validation_chunks: 1
    test_chunks: 2
  methods: [hsepsr, kernel_regression, nn]
  train_sizes: [30000]
  ranks: [1000]
  seeds: [0, 1, 2]
  model:
    ridge: 1.0e-3
    bandwidth: median
    test_length: 1
  # chosen on the validation chunks per (train_size, rank, seed) of the HSE-PSR
  tune:
    observation_ridge: [1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]
  paper_rules: [observation_ridge]
  evaluation:
    seed: 0
    n_starts: 100
    filter_steps: 100
    burn_in: 100
    predict_steps: 100
  figures:
    train_size: 30000
    rank: 1000
    seed: 0
    encoder_joint: 4
    fig4_steps: [195, 930]
    image_steps: [1, 2, 4, 8, 16]
  bench:
    hsepsr_frames: 30000
    hsepsr_small_frames: 5000
    hsepsr_dense_frames: 2000
    hsepsr_rank: 1000
    hsepsr_steps: 300
    hsepsr_starts: 100
    hsepsr_batch_steps: 20
    wam_frames: 300

# Every model on every world (issue 15) at paper scale: every shipped classic domain at up to
# 100,000 training steps, the in-hand world at its paper size (1920 steps: 64 episodes x 30
# pushes of inhand's pool, the 1312 windows of inhand), the arm at 30,000 frames (rank 1000);
# each seed of a Drake world draws from its pool in its own order, as in its experiment.
compare:
  worlds: [tiger, float-reset, cheese, paint, network, shuttle, 4x3, 4x3-corrected, 1d, 4x4,
    parr95, stand-tiger, mini-hall2, inhand, wam]
  models: [tpsr_string, tpsr_rbf, tpsr_indicator, hsepsr, kernel_regression, nn, ngram, iohmm,
    memoryless, exact, counted]
  seeds: [0, 1, 2]
  # every learned model's validation grid (the hyperparameters of its psrcore.models entry)
  tune:
    rank: [2, 5, 11]                   # the TPSRs
    window: [2, 3, 4]                  # tpsr_indicator only (the others keep <kind>.model.window)
    indicator_lengths: [window, all]   # tpsr_indicator: whole windows, or every length up to them
    hsepsr_rank: [300, 1000]           # hsepsr: incomplete-Cholesky rank
    observation_ridge: [1.0e-3, 1.0e-6]  # hsepsr: lambda of eq. 20 (the ends of wam.tune's range)
    bandwidth_scale: [0.5, 1.0, 2.0]   # kernel_regression: factor on its kernel width
    n_neighbors: [1, 5, 20]            # nn
    order: [1, 2, 3, 4]                # ngram: pairs of history
    smoothing: [0.1, 0.5]              # ngram: additive count
    n_states: [known, 4, 8]            # iohmm: known = the POMDP's own number of states
  knn: {k: 5, n_queries: 2000}
  pomdp:
    train_sizes: [10000, 30000, 100000]
    data:
      seed: 400
      validation_seed: 500
      test_seed: 700
      validation_steps: 50000  # resolves candidates 0.005 apart (config/README.md)
      test_steps: 50000  # as long as validation: the test ratios' sampling noise below the targets
    segment_steps: 100
    model: {window: 2, n_centers: 200, bandwidth: 1.0, test_length: 2}
  inhand:
    train_sizes: [960, 1920]
    segment_steps: 30
    model:
      window: 5
      n_centers: 342
      n_symbols: 12
      n_observation_centers: 12
      observation_bandwidth: 2.5
  wam:
    train_sizes: [7500, 30000]
    segment_steps: 100
    max_segments: 20
    model:
      window: 3
      n_centers: 342
      n_symbols: 12
      n_observation_centers: 12
      action_symbols: 12
      observation_components: 20
