# The controller measures the true state, without delay.
defaults:
  - schema_sensing
  - _self_

name: exact
q_std: 0.0
zeta_std: 0.0
delay: 0
seed: ${seed}
