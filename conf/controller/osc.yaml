# Prioritized operational-space control, inverse-dynamics form, augmented (dynamically
# consistent) projector: Khatib 1987; Dietrich, Ott & Albu-Schaeffer 2015 (vmsctl.baselines.osc).
# x_ddot* = x_ddot_d - K_D x~_dot - K_P x~ per task; kp = K_P (1/s^2), kd = K_D (1/s).
# No published gains for this plant: chosen by the paper's procedure (inputs of similar size
# to (12); see README "Baselines"), critically damped (K_D = 2 sqrt(K_P)).
defaults:
  - schema_controller
  - _self_

name: osc
gain_set: paper
gain_sets:
  paper:  # by the paper's procedure (see above)
    kp: 4.0
    kd: 4.0
    ks: 0.0
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # unused
sv_tol: 0.01  # the cut-off of the dynamically consistent inverses (as the hierarchy's)
