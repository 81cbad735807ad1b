# best gains of csma on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=csma scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:5}' controller.gain_set=tuned
controller: csma
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 5.0
feasible: true
objective:
  value: 0.18621700049903298
  error: 0.18621700049903298
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.11567873236830004
  pos_max_cm: 0.17934710361999082
  pos_std_mm: 0.39558268245359957
  ori_mean: 0.010959311236338507
  ori_max: 0.015654308754858386
  ori_std: 0.0029939985171148543
  energy_thrusters: 9137.528447130811
  energy_joints: 1102.3001457763
  saturated_fraction_thrusters: 0.0030571428571428572
  saturated_fraction_joints: 0.0033875
trial: 18
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 5.0
  objective: 0.18621700049903298
  error: 0.18621700049903298
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 0.11567873236830004
    pos_max_cm: 0.17934710361999082
    pos_std_mm: 0.39558268245359957
    ori_mean: 0.010959311236338507
    ori_max: 0.015654308754858386
    ori_std: 0.0029939985171148543
    energy_thrusters: 9137.528447130811
    energy_joints: 1102.3001457763
    saturated_fraction_thrusters: 0.0030571428571428572
    saturated_fraction_joints: 0.0033875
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
  - 0.3
  - 30.0
  kd:
  - 0.3
  - 30.0
  ks:
  - 0.5
  - 50.0
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=csma
- scenario=paper
reproduce: python -m benchmarks.run controller=csma scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:5}'
  controller.gain_set=tuned
study:
  name: aiauv-csma-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 6891523d967d88314838f30d2efed3ea3e304dfcdb2af66d21bc71a11fb53ae2
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 4111de4f25684a523d43ff81fe9f163d767e0441
  dirty: false
  config_sha256: 0c22959b0036290e67d42d1665c8d18d41d72a6f7521a33d7739f3a9e34501b2
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
