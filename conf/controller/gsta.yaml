# Generalized super-twisting (Moreno & Osorio 2012) on the hierarchy's sliding variables:
# (14) with -K_s sgn(s) replaced by -k1 phi1(s) + w, w_dot = -k2 phi2(s) (vmsctl.baselines.sta).
# K'_p, K'_d: the paper's values for (14), (16). k1, k2, k3: no published set for
# this plant; by the paper's procedure (inputs of similar size to (12)) on the paper's
# scenario (5 s, steady state after 3 s; thruster energy / (12)'s, mean EE error):
# (k1, k2, k3) = (5, 5, 1): 8.5x, 11.7 cm; (5, 5, 0.05): 7.5x, 1.6 cm; (2, 2, 0.5): 16x,
# 18 cm; (8, 4, 0.2): 2.3x, 0.45 cm, chosen. The linear terms need k1 large vs k2.
# w: held over each RK4 step, advanced at step boundaries; clamped under saturation.
defaults:
  - schema_controller
  - _self_

name: gsta
gain_set: paper
gain_sets:
  paper:  # K'_p, K'_d of (14); k1, k2, k3 by the paper's procedure (see above)
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.2
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.00441 vs the paper gains' 0.0113; (12) paper = 1); trial 14: k1=7.568, k2=2.137, k3=1.991
    # provenance: benchmarks/tuned/aiauv-gsta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 7.568
    k2: 2.137
    k3: 1.991
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.161 vs the paper gains' 0.54; (12) uvms = 1); trial 26: k1=7.46, k2=20.06, k3=0.1136
    # provenance: benchmarks/tuned/uvms-gsta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 7.46
    k2: 20.06
    k3: 0.1136
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 0.00292 vs the paper gains' 0.289; (12) space = 1); trial 20: k1=56.83, k2=28.3, k3=0.262
    # provenance: benchmarks/tuned/space-gsta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 56.83
    k2: 28.3
    k3: 0.262
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
k1: ${.gain_sets.${.gain_set}.k1}
k2: ${.gain_sets.${.gain_set}.k2}
k3: ${.gain_sets.${.gain_set}.k3}
eps: 0.01
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
anti_windup: true
