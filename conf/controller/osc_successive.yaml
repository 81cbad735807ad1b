# Prioritized operational-space control, inverse-dynamics form, SUCCESSIVE projector (the ablation; no strict priority), otherwise as osc (dynamically
# consistent) projector: Khatib 1987; Dietrich, Ott & Albu-Schaeffer 2015 (vmsctl.baselines.osc).
# x_ddot* = x_ddot_d - K_D x~_dot - K_P x~ per task; kp = K_P (1/s^2), kd = K_D (1/s).
# No published gains for this plant: chosen by the paper's procedure (inputs of similar size
# to (12)), critically damped (K_D = 2 sqrt(K_P)), among K_P = 1, 4, 10, 25 on the paper's
# scenario (5 s, steady state after 3 s; thruster energy / (12)'s, mean EE error):
# K_P = 1: 2.2x, 22.9 cm; 10: 2.0x, 3.9 cm; 25: 19x (71 % saturated), 13.5 cm. Every tried
# set uses more input than (12); K_P = 10 is the closest and the most accurate.
defaults:
  - schema_controller
  - _self_

name: osc_successive
gain_set: paper
gain_sets:
  paper:  # by the paper's procedure (see above)
    kp: 10.0
    kd: 6.3
    ks: 0.0
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.291 vs the paper gains' 2.65; (12) paper = 1); trial 29: kp=99.06, kd=57.69
    # provenance: benchmarks/tuned/aiauv-osc_successive/best.yaml
    kp: 99.06
    kd: 57.69
    ks: 0
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 2 vs the paper gains' 3.19; (12) uvms = 1); trial 13: kp=98.19, kd=54.85
    # provenance: benchmarks/tuned/uvms-osc_successive/best.yaml
    kp: 98.19
    kd: 54.85
    ks: 0
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 0.497 vs the paper gains' 2.84; (12) space = 1); trial 26: kp=60.3, kd=62.66
    # provenance: benchmarks/tuned/space-osc_successive/best.yaml
    kp: 60.3
    kd: 62.66
    ks: 0
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
eps: 0.01  # unused
sv_tol: 0.01  # the cut-off of the dynamically consistent inverses (as the hierarchy's)
