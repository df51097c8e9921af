$schema: "https://json-schema.org/draft/2020-12/schema"
description: psr-workbench configuration (documented key by key in config/README.md)
type: object
additionalProperties: false
required: [arcube]

$defs:
  n_objects:
    type: integer
    minimum: 2
    maximum: 1716
    description: number of ARcubes; at most C(13, 6) = 1716 distinct tag sets
  planner:
    type: string
    enum: [greedy_mi, lookahead_mi, random]
  seed:
    type: integer
    minimum: 0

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
        required: [n_objects, beliefs, reference_beliefs]
        properties:
          n_objects: {$ref: "#/$defs/n_objects"}
          beliefs: {type: integer, minimum: 1}
          reference_beliefs: {type: integer, minimum: 1}
