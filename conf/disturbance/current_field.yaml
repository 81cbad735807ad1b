# A slowly varying ocean current (world frame): mean `current` plus, per axis, 4 seeded
# sinusoids with periods in [current_period / 2, 2 current_period] scaled to `current_std`;
# through MuJoCo's opt.wind (uniform in space), updated at every step start.
defaults:
  - schema_disturbance
  - _self_

name: current_field
kind: current_field
value: 0.0
current: [0.1, 0.0, 0.0]  # m/s, mean
current_std: 0.05  # m/s
current_period: 60.0  # s
seed: ${seed}
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
