# Wave-like forcing: per component a sum of 32 sinusoids with a JONSWAP spectrum (peak period
# T_p, peak enhancement gamma; gamma = 1 is Pierson-Moskowitz), random phases (seeded), scaled
# to standard deviation `value` (N, N m; paper coordinates). No wave-body hydrodynamics.
defaults:
  - schema_disturbance
  - _self_

name: waves
kind: waves
value: 1.0  # std per component
peak_period: 8.0  # s
gamma: 3.3
seed: ${seed}
scale: ${scenario.disturbance_scale}  # absolute | authority (vmsctl.authority); the scenario's
