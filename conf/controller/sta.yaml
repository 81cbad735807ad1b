# Super-twisting (Levant 1993; GSTA with k3 = 0) on the hierarchy's sliding variables:
# (14) with -K_s sgn(s) replaced by -k1 phi1(s) + w, w_dot = -k2 phi2(s) (vmsctl.baselines.sta).
# K'_p, K'_d: the paper's values for (14), (16). k1, k2: no published set for this plant;
# chosen by the paper's procedure (inputs of similar size to (12): the thruster energy of the
# 20 s paper scenario within the band of the paper's four laws; see README "Baselines").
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
    k1: 5.0
    k2: 5.0
    k3: 0.0  # STA: k3 = 0 (fixed)
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
k1: ${.gain_sets.${.gain_set}.k1}
k2: ${.gain_sets.${.gain_set}.k2}
k3: ${.gain_sets.${.gain_set}.k3}
eps: 0.01
sv_tol: 0.01  # singular-value cut-off of the weighted pseudo-inverse
anti_windup: true
