# A digital controller: zero-order hold at control_rate (evaluated once per sampling period, at
# the sampling instant) instead of at each of RK4's four stages, so faster than `default`:
# measured real-time factor 2.1-3.3x that of `default` at 1 kHz (7 s runs of (12) and (16),
# both modes in one process, on a shared 2-core machine at load 13; issue 18 measured 1.4-2.1x
# with rtf 8.2 vs 3.9-5.9). The factor depends on the machine and the law: measure your own.
defaults:
  - default
  - _self_

control: sampled
control_rate: 1000.0  # Hz; its period must be a whole multiple of timestep
