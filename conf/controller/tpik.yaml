# Singularity-robust kinematic task priority (Chiaverini 1997; Antonelli 2018) with damped
# least squares and variable damping, plus a model-based velocity PI loop with restoring-force
# compensation (vmsctl.baselines.tpik):
#   tau = M zr_dot + C zr + D zr + g + kd M (zr - zeta) + ki M int(zr - zeta)
# kp: kinematic gain (1/s), kd: k_v (1/s), ki: k_i (1/s^2), both on M-scaled errors.
# Published set (Trekel et al. 2025, BlueROV2 + Alpha 5): kinematic gain 4, SVD damping 0.005,
# K_p 10, K_i 25: `controller.gain_set=published`; on this plant it saturates the thrusters
# (28 %) and uses 8.5x the thruster energy of (12) (paper scenario, 5 s, steady state after
# 3 s: 0.27 cm). The default `paper` set: by the paper's procedure (inputs of similar size to
# (12)): 1.3x (12)'s thruster energy, 2.5 cm on the same run.
defaults:
  - schema_controller
  - _self_

name: tpik
gain_set: paper
gain_sets:
  paper:  # by the paper's procedure (see above)
    kp: 1.0
    kd: 5.0
    ks: 0.0
    ki: 5.0
    dls_damping: 0.05
  published:  # Trekel et al. 2025
    kp: 4.0
    kd: 10.0
    ks: 0.0
    ki: 25.0
    dls_damping: 0.005
  # the plant's tuned set (plant.tuned_gain_set: tuned_aiauv, tuned_uvms, tuned_space; null where
  # this law has none for the plant)
  tuned: ${oc.select:controller.gain_sets.${plant.tuned_gain_set},null}
  tuned_aiauv:  # benchmarks.tune on aiauv, scenario=paper, 30 trials, seed 0: feasible
    # (error 0.0431 vs the paper gains' 1.7; (12) paper = 1); trial 25: kp=3.661, kd=0.821, ki=32.64, dls_damping=0.01442
    # provenance: benchmarks/tuned/aiauv-tpik/best.yaml
    kp: 3.661
    kd: 0.821
    ks: 0
    ki: 32.64
    dls_damping: 0.01442
  tuned_uvms:  # benchmarks.tune on uvms, scenario=uvms, 30 trials, seed 0: feasible
    # (error 0.584 vs the paper gains' 3.99; (12) uvms = 1); trial 23: kp=1.306, kd=1.349, ki=4, dls_damping=0.1172
    # provenance: benchmarks/tuned/uvms-tpik/best.yaml
    kp: 1.306
    kd: 1.349
    ks: 0
    ki: 4
    dls_damping: 0.1172
  tuned_space:  # benchmarks.tune on space, scenario=space, 30 trials, seed 0: feasible
    # (error 0.00694 vs the paper gains' 0.0665; (12) space = 1); trial 25: kp=1.915, kd=4.937, ki=48.54, dls_damping=0.006604
    # provenance: benchmarks/tuned/space-tpik/best.yaml
    kp: 1.915
    kd: 4.937
    ks: 0
    ki: 48.54
    dls_damping: 0.006604
kp: ${.gain_sets.${.gain_set}.kp}
kd: ${.gain_sets.${.gain_set}.kd}
ks: ${.gain_sets.${.gain_set}.ks}
ki: ${.gain_sets.${.gain_set}.ki}
dls_damping: ${.gain_sets.${.gain_set}.dls_damping}
dls_eps: 0.1  # variable damping below this smallest singular value
eps: 0.01  # unused
sv_tol: 0.01  # cut-off of the plain pseudo-inverse in the projectors
anti_windup: true
