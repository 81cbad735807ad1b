# best gains of tpik on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=tpik scenario=paper '+controller.gain_sets.tuned={kp:3.661,kd:0.821,ks:0,ki:32.64,dls_damping:0.01442}' controller.gain_set=tuned
controller: tpik
gain_sets:
  tuned:
    kp: 3.661
    kd: 0.821
    ks: 0.0
    ki: 32.64
    dls_damping: 0.01442
feasible: true
objective:
  value: 0.04306392104645061
  error: 0.04306392104645061
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.11319945347567623
  pos_max_cm: 0.19075147552606186
  pos_std_mm: 0.5626180534033712
  ori_mean: 0.0007560023352497739
  ori_max: 0.0013754357327371823
  ori_std: 0.0003915378788856024
  energy_thrusters: 10183.935290278998
  energy_joints: 769.2602082709247
  pos_rate: 0.011964351969863571
  saturated_fraction_thrusters: 0.010371428571428571
  saturated_fraction_joints: 0.0035
trial: 25
searched:
  kp: 3.661
  kd: 0.821
  ki: 32.64
  dls_damping: 0.01442
paper_gains:
  gain_set: paper
  gains:
    kp: 1.0
    kd: 5.0
    ks: 0.0
    ki: 5.0
    dls_damping: 0.05
  objective: 1.7021079134294335
  error: 1.7021079134294335
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 4.819517822527981
    pos_max_cm: 18.233421353618343
    pos_std_mm: 52.12001793379486
    ori_mean: 0.022777733442757252
    ori_max: 0.07043879159932497
    ori_std: 0.017860858354371206
    energy_thrusters: 7963.414140428777
    energy_joints: 601.4813771964702
    pos_rate: 0.16820263704892652
    saturated_fraction_thrusters: 0.009792857142857143
    saturated_fraction_joints: 0.0064875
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
  kp:
  - 0.1
  - 10.0
  kd:
  - 0.5
  - 50.0
  ki:
  - 0.5
  - 50.0
  dls_damping:
  - 0.001
  - 0.5
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=tpik
- scenario=paper
reproduce: python -m benchmarks.run controller=tpik scenario=paper '+controller.gain_sets.tuned={kp:3.661,kd:0.821,ks:0,ki:32.64,dls_damping:0.01442}'
  controller.gain_set=tuned
study:
  name: aiauv-tpik-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 5e9ec095d7333afb1fe9d41697b00051aae5098136ecd8fb2b77cc08fa8e9fb8
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: fc87c3000ce2c2d07ebae80ef26e4854ebe10b99
  dirty: false
  config_sha256: ee8a98aea9fab9d9c6ed60eea33d64214be0de4bcd130107b2f2baff40a56419
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
