# Super-twisting (Levant 1993; GSTA with k3 = 0) on the hierarchy's sliding variables:
# (14) with -K_s sgn(s) replaced by -k1 phi1(s) + w, w_dot = -k2 phi2(s) (vmsctl.baselines.sta).
# K'_p, K'_d: the paper's values for (14), (16). k1, k2: no published set for
# this plant; by the paper's procedure (inputs of similar size to (12)) on the paper's
# scenario (5 s, steady state after 3 s; thruster energy / (12)'s, mean EE error):
# (k1, k2) = (5, 5): 4.2x, 0.65 cm; (2, 2): 9.6x, 8.8 cm (k1 too small for k2: saturated
# oscillation); (8, 4): 3.3x, 0.66 cm, chosen (least input at that error).
# w: held over each RK4 step, advanced at step boundaries; clamped under saturation.
defaults:
  - schema_controller
  - _self_

name: sta
gain_set: paper
gain_sets:
  paper:  # K'_p, K'_d of (14); k1, k2, k3 by the paper's procedure (see above)
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.0  # STA: k3 = 0 (fixed)
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.0133 vs the paper gains' 0.019; (12) paper = 1); trial 14: k1=37.19, k2=1.316
    # provenance: benchmarks/tuned/aiauv-sta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 37.19
    k2: 1.316
    k3: 0
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.191 vs the paper gains' 0.642; (12) uvms = 1); trial 4: k1=4.434, k2=33.31
    # provenance: benchmarks/tuned/uvms-sta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 4.434
    k2: 33.31
    k3: 0
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 0.003 vs the paper gains' 0.34; (12) space = 1); trial 29: k1=49.75, k2=26.8
    # provenance: benchmarks/tuned/space-sta/best.yaml
    kp: 3
    kd: 3
    ks: 0
    k1: 49.75
    k2: 26.8
    k3: 0
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
k1: ${.gain_sets.${.gain_set}.k1}
k2: ${.gain_sets.${.gain_set}.k2}
k3: ${.gain_sets.${.gain_set}.k3}
eps: 0.01
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
anti_windup: true
