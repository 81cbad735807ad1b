# f = 0.
defaults:
  - schema_disturbance
  - _self_

name: none
kind: none
value: 0.0
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
