# The paper's disturbance: f = 1 in every component of (3b) (paper coordinates: body-fixed base
# linear, base angular, joints; N, N m).
defaults:
  - schema_disturbance
  - _self_

name: paper
kind: constant
value: 1.0
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
