# f = value for t >= t_start, 0 before (disturbance rejection after the transient).
# With scenario=short (7 s) use e.g. disturbance.t_start=6.
defaults:
  - schema_disturbance
  - _self_

name: step
kind: step
value: 1.0
t_start: 10.0  # s
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
