# Gaussian measurement noise on q and zeta (per-channel std, MuJoCo's velocity coordinates:
# base linear 3 (world), base angular 3 (body), then the joints), one draw per step, seeded;
# `sensing.delay=n` adds n control updates of command delay.
defaults:
  - schema_sensing
  - _self_

name: noisy
# 1 mm / 1 mrad (position-level: base position, base attitude, joint angles)
q_std: 0.001
# 1 mm/s / 1 mrad/s
zeta_std: 0.001
delay: 0
seed: ${seed}
