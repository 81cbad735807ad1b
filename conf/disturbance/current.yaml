# A uniform ocean current (world frame, m/s) through MuJoCo's opt.wind; it acts through the
# plant's fluid forces (not through f).
defaults:
  - schema_disturbance
  - _self_

name: current
kind: current
value: 0.0
current: [0.1, 0.0, 0.0]  # m/s
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
