# best gains of sta on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=sta scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:37.19,k2:1.316,k3:0}' controller.gain_set=tuned
controller: sta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 37.19
    k2: 1.316
    k3: 0.0
feasible: true
objective:
  value: 0.013339201383510812
  error: 0.013339201383510812
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.009143529791469103
  pos_max_cm: 0.043643160787530916
  pos_std_mm: 0.08447239491632645
  ori_mean: 0.000767409930256107
  ori_max: 0.0030162580640882637
  ori_std: 0.0008034024648263439
  energy_thrusters: 10236.13711855327
  energy_joints: 1101.1170699445518
  pos_rate: 0.021388590694310535
  saturated_fraction_thrusters: 0.010014285714285715
  saturated_fraction_joints: 0.01114375
trial: 14
searched:
  k1: 37.19
  k2: 1.316
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.0
  objective: 11.317888187443382
  error: 0.01901571160228851
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 0.04105733478194818
    pos_max_cm: 0.30251443980341053
    pos_std_mm: 0.8234042528651377
    ori_mean: 0.0005174964584207257
    ori_max: 0.004029152511307007
    ori_std: 0.0007359834912604159
    energy_thrusters: 12534.281708459446
    energy_joints: 1272.3500127365667
    pos_rate: 0.700497333552864
    saturated_fraction_thrusters: 0.01175
    saturated_fraction_joints: 0.01735
reference:
  law: standard
  gain_set: paper
  gains:
    kp: 1.2
    kd: 200.0
    ks: 0.0
  metrics:
    status: ok
    pos_mean_cm: 1.7409988303846342
    pos_max_cm: 2.567415364500097
    pos_std_mm: 5.695679761285617
    ori_mean: 0.035815899902962064
    ori_max: 0.053631090699753255
    ori_std: 0.006646313056558519
    energy_thrusters: 10265.57714440588
    energy_joints: 953.168610359569
    pos_rate: 0.03606124747257183
    saturated_fraction_thrusters: 0.0102
    saturated_fraction_joints: 0.016975
budgets:
  energy: 1.2
  saturation: 1.5
  saturation_floor: 0.01
space:
  k1:
  - 0.8
  - 80.0
  k2:
  - 0.4
  - 40.0
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=sta
- scenario=paper
reproduce: python -m benchmarks.run controller=sta scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:37.19,k2:1.316,k3:0}'
  controller.gain_set=tuned
study:
  name: aiauv-sta-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: ae5d0eb99d9573d877a451394b68234a7ad53c94142e72a6af12d6a166511213
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: fc87c3000ce2c2d07ebae80ef26e4854ebe10b99
  dirty: false
  config_sha256: e3cc6bca5a8e650609446e21074146049c7c1271760cd397423b8e8f11455194
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
