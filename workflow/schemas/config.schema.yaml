$schema: "https://json-schema.org/draft/2020-12/schema"
description: psr-workbench configuration (documented key by key in config/README.md)
type: object
additionalProperties: false
required: [arcube, compare, inhand, srl, wam]

$defs:
  n_objects:
    type: integer
    minimum: 2
    maximum: 1716
    description: number of ARcubes; at most C(13, 6) = 1716 distinct tag sets
  planner:
    type: string
    description: one of psrcore.experiments.arcube.DECLARATION.methods (checked by its check_config)
  seed:
    type: integer
    minimum: 0
  positive_int:
    type: integer
    minimum: 1
  rule_resources:
    type: object
    additionalProperties: false
    required: [mem_mb, runtime]
    properties:
      mem_mb: {type: integer, minimum: 1, description: memory per job in MB}
      runtime: {type: integer, minimum: 1, description: wall-clock limit per job in minutes}
  tune:
    type: object
    description: candidates per tuned parameter (names and values checked against the declaration)
    additionalProperties: {type: array, minItems: 1}
  paper_rules:
    type: array
    uniqueItems: true
    description: departures whose paper value also runs on test (names checked against the declaration)
    items: {type: string}
  selection_metric:
    type: string
    description: validation metric that picks tuned values (checked against the declaration)
  int_list:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 1}
  compare_sizes:
    type: array
    minItems: 1
    uniqueItems: true
    description: training sizes in steps
    items: {type: integer, minimum: 2}
  compare_model:
    type: object
    additionalProperties: false
    required: [window, n_centers]
    properties:
      window: {$ref: "#/$defs/positive_int"}
      n_centers: {$ref: "#/$defs/positive_int"}
      indicator_centers: {$ref: "#/$defs/positive_int"}
      bandwidth: {type: number, exclusiveMinimum: 0}
      decay: {type: number, exclusiveMinimum: 0, maximum: 1}
      subsequence_length: {$ref: "#/$defs/positive_int"}
      n_symbols: {$ref: "#/$defs/positive_int"}
      n_observation_centers: {$ref: "#/$defs/positive_int"}
      observation_bandwidth: {type: number, exclusiveMinimum: 0}
      action_symbols: {$ref: "#/$defs/positive_int"}
      observation_components: {$ref: "#/$defs/positive_int"}
      observation_symbols: {$ref: "#/$defs/positive_int"}
      hsepsr_rank: {$ref: "#/$defs/positive_int"}
      ridge: {type: number, exclusiveMinimum: 0}
      observation_ridge: {type: number, exclusiveMinimum: 0}
      test_length: {$ref: "#/$defs/positive_int"}
  compare_drake_world:
    type: object
    additionalProperties: false
    required: [train_sizes, segment_steps, model]
    properties:
      train_sizes: {$ref: "#/$defs/compare_sizes"}
      segment_steps: {$ref: "#/$defs/positive_int"}
      max_segments: {$ref: "#/$defs/positive_int"}
      model: {$ref: "#/$defs/compare_model"}

properties:
  arcube:
    type: object
    additionalProperties: false
    required:
      - n_objects
      - planners
      - seeds
      - trials
      - detection_noise
      - entropy_threshold
      - max_actions
      - lookahead_depth
      - fig5
      - fig7
      - bench
    properties:
      n_objects:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/n_objects"}
      planners:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/planner"}
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/seed"}
      trials:
        type: integer
        minimum: 1
      detection_noise:
        type: number
        minimum: 0
        exclusiveMaximum: 0.5
      entropy_threshold:
        type: number
        exclusiveMinimum: 0
      max_actions:
        type: integer
        minimum: 1
      lookahead_depth:
        type: integer
        minimum: 1
        maximum: 3
      fig5:
        type: object
        additionalProperties: false
        required: [n_objects, planner, seed, trial]
        properties:
          n_objects: {$ref: "#/$defs/n_objects"}
          planner: {$ref: "#/$defs/planner"}
          seed: {$ref: "#/$defs/seed"}
          trial: {type: integer, minimum: 0}
      fig7:
        type: object
        additionalProperties: false
        required: [n_objects, trials]
        properties:
          n_objects: {$ref: "#/$defs/n_objects"}
          trials: {type: integer, minimum: 1}
      bench:
        type: object
        additionalProperties: false
        required: [n_objects, beliefs, reference_beliefs, lookahead_trials]
        properties:
          n_objects: {$ref: "#/$defs/n_objects"}
          beliefs: {type: integer, minimum: 1}
          reference_beliefs: {type: integer, minimum: 1}
          lookahead_trials: {type: integer, minimum: 1}

  compare:
    type: object
    additionalProperties: false
    description: every model on every world (issue 15); config/README.md
    required: [worlds, models, seeds, knn, pomdp, inhand, wam]
    properties:
      worlds:
        type: array
        minItems: 1
        uniqueItems: true
        description: shipped POMDP domains (psrcore/domains/pomdp/) and Drake worlds (inhand, wam)
        items: {type: string}
      models:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}
      seeds: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/seed"}}
      validation_seeds: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/seed"}}
      tune: {$ref: "#/$defs/tune"}
      model_plugins:
        type: array
        uniqueItems: true
        description: modules whose import registers more models in psrcore.models
        items: {type: string}
      selection_metric: {$ref: "#/$defs/selection_metric"}
      knn:
        type: object
        additionalProperties: false
        required: [k, n_queries]
        properties:
          k: {$ref: "#/$defs/positive_int"}
          n_queries: {$ref: "#/$defs/positive_int"}
      pomdp:
        type: object
        additionalProperties: false
        required: [train_sizes, data, segment_steps, model]
        properties:
          train_sizes: {$ref: "#/$defs/compare_sizes"}
          segment_steps: {$ref: "#/$defs/positive_int"}
          max_segments: {$ref: "#/$defs/positive_int"}
          data:
            type: object
            additionalProperties: false
            required: [seed, validation_seed, test_seed, validation_steps, test_steps]
            properties:
              seed: {$ref: "#/$defs/seed"}
              validation_seed: {$ref: "#/$defs/seed"}
              test_seed: {$ref: "#/$defs/seed"}
              validation_steps: {$ref: "#/$defs/positive_int"}
              test_steps: {$ref: "#/$defs/positive_int"}
          model: {$ref: "#/$defs/compare_model"}
      inhand: {$ref: "#/$defs/compare_drake_world"}
      wam: {$ref: "#/$defs/compare_drake_world"}
  inhand:
    type: object
    additionalProperties: false
    required: [world, data, features, ranks, n_windows, seeds, model, space, goals_max_steps,
               figures, bench]
    properties:
      world:
        type: object
        description: >-
          overrides of envs_drake.inhand_params.InHandParams fields (nested: plant, contact,
          gains); names and values are checked by the dataclass before any job (check_world)
      data:
        type: object
        additionalProperties: false
        required: [seed, validation_seed, test_seed, train_chunks, episodes_per_chunk,
                   actions_per_episode, validation_sequences, validation_loops, test_sequences,
                   test_actions]
        properties:
          seed: {$ref: "#/$defs/seed"}
          validation_seed: {$ref: "#/$defs/seed"}
          test_seed: {$ref: "#/$defs/seed"}
          train_chunks: {$ref: "#/$defs/positive_int"}
          episodes_per_chunk: {$ref: "#/$defs/positive_int"}
          actions_per_episode: {type: integer, minimum: 2}
          validation_sequences: {type: integer, minimum: 0}
          validation_loops: {$ref: "#/$defs/positive_int"}
          test_loops: {$ref: "#/$defs/positive_int"}
          test_sequences: {type: integer, minimum: 0}
          test_actions: {type: integer, minimum: 2}
      features:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}  # psrcore.experiments.inhand.DECLARATION.methods
      ranks: {$ref: "#/$defs/int_list"}
      n_windows: {$ref: "#/$defs/int_list"}
      closed_loop_windows: {$ref: "#/$defs/int_list"}
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/seed"}
      model:
        type: object
        additionalProperties: false
        required: [window, n_centers, n_symbols, n_observation_centers, decay,
                   subsequence_length]
        properties:
          window: {$ref: "#/$defs/positive_int"}
          n_centers: {$ref: "#/$defs/positive_int"}
          n_symbols: {type: integer, minimum: 2}
          n_observation_centers: {type: integer, minimum: 2}
          decay: {type: number, exclusiveMinimum: 0, maximum: 1}
          subsequence_length: {$ref: "#/$defs/positive_int"}
      tune: {$ref: "#/$defs/tune"}
      plan_tune: {$ref: "#/$defs/tune"}
      paper_rules: {$ref: "#/$defs/paper_rules"}
      selection_metric: {$ref: "#/$defs/selection_metric"}
      policies:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}  # psrcore.experiments.inhand.POLICIES
      space:
        type: object
        additionalProperties: false
        # n_neighbors, uncertainty_threshold, transition_label_gap, policy_neighbors and
        # learn_transitions may be tuned in plan_tune instead (checked by the workflow)
        required: [discount, min_steps, max_steps]
        properties:
          n_neighbors: {$ref: "#/$defs/positive_int"}
          uncertainty_threshold: {type: number, exclusiveMinimum: 0}
          transition_label_gap:
            oneOf:
              - {type: "null"}
              - {type: number, exclusiveMinimum: 0}
          policy_neighbors: {$ref: "#/$defs/positive_int"}
          learn_transitions: {type: boolean}
          discount: {type: number, minimum: 0, exclusiveMaximum: 1}
          min_steps: {$ref: "#/$defs/positive_int"}
          max_steps: {$ref: "#/$defs/positive_int"}
      goals_max_steps: {$ref: "#/$defs/positive_int"}
      figures:
        type: object
        additionalProperties: false
        required: [rank, n_windows, seed]
        properties:
          rank: {$ref: "#/$defs/positive_int"}
          n_windows: {$ref: "#/$defs/positive_int"}
          seed: {$ref: "#/$defs/seed"}
      bench:
        type: object
        additionalProperties: false
        required: [actions, goals_max_steps]
        properties:
          actions: {$ref: "#/$defs/positive_int"}
          goals_max_steps: {$ref: "#/$defs/positive_int"}
          time_steps:
            type: array
            minItems: 2
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 0.01}
          fidelity_actions: {$ref: "#/$defs/positive_int"}

  srl:
    type: object
    additionalProperties: false
    required: [seeds, k, n_neighbors, max_fit_samples, inhand, wam]
    properties:
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/seed"}
      k: {$ref: "#/$defs/positive_int"}
      n_neighbors: {$ref: "#/$defs/positive_int"}
      max_fit_samples: {type: integer, minimum: 10}
      inhand:
        type: object
        additionalProperties: false
        required: [features, n_components]
        properties:
          features: {type: string}  # one of inhand.features
          n_components: {$ref: "#/$defs/positive_int"}
      wam:
        type: object
        additionalProperties: false
        required: [n_components, rank]
        properties:
          n_components: {$ref: "#/$defs/positive_int"}
          rank: {$ref: "#/$defs/positive_int"}
  resources:
    type: object
    description: cluster resources per rule name (workflow/profiles/slurm); `default` for the rest
    required: [default]
    additionalProperties: {$ref: "#/$defs/rule_resources"}
    default:
      default: {mem_mb: 2000, runtime: 30}

  wam:
    type: object
    additionalProperties: false
    required: [world, data, methods, train_sizes, ranks, seeds, model, evaluation, figures,
               bench]
    properties:
      world:
        type: object
        description: >-
          overrides of envs_drake.wam_params.WamParams fields (nested: plant); names and values
          are checked by the dataclass before any job (check_world)
      data:
        type: object
        additionalProperties: false
        required: [seed, validation_seed, test_seed, chunk_frames, train_chunks,
                   validation_chunks, test_chunks]
        properties:
          seed: {$ref: "#/$defs/seed"}
          validation_seed: {$ref: "#/$defs/seed"}
          test_seed: {$ref: "#/$defs/seed"}
          chunk_frames: {type: integer, minimum: 2}
          train_chunks: {$ref: "#/$defs/positive_int"}
          validation_chunks: {$ref: "#/$defs/positive_int"}
          test_chunks: {$ref: "#/$defs/positive_int"}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string}  # psrcore.experiments.wam.DECLARATION.methods
      train_sizes:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 2}
      ranks: {$ref: "#/$defs/int_list"}
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/seed"}
      model:
        type: object
        additionalProperties: false
        required: [ridge, bandwidth, test_length]
        properties:
          ridge: {type: number, exclusiveMinimum: 0}
          bandwidth:
            oneOf:
              - {const: median}
              - {type: number, exclusiveMinimum: 0}
              - type: array
                minItems: 2
                maxItems: 2
                items:
                  oneOf:
                    - {const: median}
                    - {type: number, exclusiveMinimum: 0}
          test_length: {$ref: "#/$defs/positive_int"}
      tune: {$ref: "#/$defs/tune"}
      paper_rules: {$ref: "#/$defs/paper_rules"}
      selection_metric: {$ref: "#/$defs/selection_metric"}
      evaluation:
        type: object
        additionalProperties: false
        required: [seed, n_starts, filter_steps, burn_in, predict_steps]
        properties:
          seed: {$ref: "#/$defs/seed"}
          n_starts: {$ref: "#/$defs/positive_int"}
          filter_steps: {$ref: "#/$defs/positive_int"}
          burn_in: {type: integer, minimum: 0}
          predict_steps: {$ref: "#/$defs/positive_int"}
      figures:
        type: object
        additionalProperties: false
        required: [train_size, rank, seed, encoder_joint, fig4_steps, image_steps]
        properties:
          train_size: {type: integer, minimum: 2}
          rank: {$ref: "#/$defs/positive_int"}
          seed: {$ref: "#/$defs/seed"}
          encoder_joint: {type: integer, minimum: 1, maximum: 7}
          fig4_steps: {$ref: "#/$defs/int_list"}
          image_steps: {$ref: "#/$defs/int_list"}
      bench:
        type: object
        additionalProperties: false
        required: [hsepsr_frames, hsepsr_small_frames, hsepsr_dense_frames, hsepsr_rank,
                   hsepsr_steps, hsepsr_starts, hsepsr_batch_steps, wam_frames]
        properties:
          # the benchmark's babbling holds each target 10-60 frames: fewer than ~300 frames
          # can leave the median trick without distinct actions
          hsepsr_frames: {type: integer, minimum: 300}
          hsepsr_small_frames: {type: integer, minimum: 300}
          hsepsr_dense_frames: {type: integer, minimum: 300}
          hsepsr_rank: {$ref: "#/$defs/positive_int"}
          hsepsr_steps: {$ref: "#/$defs/positive_int"}
          hsepsr_starts: {$ref: "#/$defs/positive_int"}
          hsepsr_batch_steps: {$ref: "#/$defs/positive_int"}
          wam_frames: {$ref: "#/$defs/positive_int"}
