# f = value * sin(2 pi frequency t), every component.
defaults:
  - schema_disturbance
  - _self_

name: sinusoid
kind: sinusoid
value: 1.0
frequency: 0.1  # Hz
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
