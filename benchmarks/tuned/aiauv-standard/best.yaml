# best gains of standard on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=standard scenario=paper '+controller.gain_sets.tuned={kp:2.883,kd:374.1,ks:0}' controller.gain_set=tuned
controller: standard
gain_sets:
  tuned:
    kp: 2.883
    kd: 374.1
    ks: 0.0
feasible: true
objective:
  value: 0.25401428851785846
  error: 0.25401428851785846
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.48058308911631464
  pos_max_cm: 0.8044767467555815
  pos_std_mm: 1.9587782211693494
  ori_mean: 0.00830892548872432
  ori_max: 0.011738020865055014
  ori_std: 0.0015380489608797958
  energy_thrusters: 8876.52064842369
  energy_joints: 992.8686300855836
  saturated_fraction_thrusters: 0.0082
  saturated_fraction_joints: 0.00443125
trial: 21
paper_gains:
  gain_set: paper
  gains:
    kp: 1.2
    kd: 200.0
    ks: 0.0
  objective: 1.0
  error: 1.0
  feasible: true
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
    saturated_fraction_thrusters: 0.0102
    saturated_fraction_joints: 0.016975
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
    saturated_fraction_thrusters: 0.0102
    saturated_fraction_joints: 0.016975
budgets:
  energy: 1.2
  saturation: 1.5
  saturation_floor: 0.01
space:
  kp:
  - 0.1
  - 20.0
  kd:
  - 20.0
  - 2000.0
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=standard
- scenario=paper
reproduce: python -m benchmarks.run controller=standard scenario=paper '+controller.gain_sets.tuned={kp:2.883,kd:374.1,ks:0}'
  controller.gain_set=tuned
study:
  name: aiauv-standard-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 5133ee490da7c0c928155a7c0fdfe0f2b781d9ea712bd92f3480bb3adf82d1f2
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 9bacf13f013e9d9207caa5c45c04cd6e975f9ea9
  dirty: true
  config_sha256: 9cb0c9348a73b0e25e8ae1f573ca6cda6a9e487796937d1c437d56c0fd9c67c1
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
