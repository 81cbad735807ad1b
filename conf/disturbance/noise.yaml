# Seeded band-limited noise (a deterministic function of t), standard deviation `value` per
# component; the seed follows the experiment's seed.
defaults:
  - schema_disturbance
  - _self_

name: noise
kind: noise
value: 1.0  # standard deviation
bandwidth: 1.0  # Hz
seed: ${seed}
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
