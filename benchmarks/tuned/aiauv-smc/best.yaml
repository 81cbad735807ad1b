# best gains of smc on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=smc scenario=paper '+controller.gain_sets.tuned={kp:2.151,kd:14.93,ks:2.49}' controller.gain_set=tuned
controller: smc
gain_sets:
  tuned:
    kp: 2.151
    kd: 14.93
    ks: 2.49
feasible: false
objective:
  value: 41.79562949926794
  error: 0.5595000213441611
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.16837940084366204
  pos_max_cm: 1.6624418864358725
  pos_std_mm: 3.532894338857338
  ori_mean: 0.036614085526206944
  ori_max: 0.04306757487478033
  ori_std: 0.004592174340356542
  energy_thrusters: 20243.312903019138
  energy_joints: 2843.4446351811207
  saturated_fraction_thrusters: 0.0039357142857142854
  saturated_fraction_joints: 0.05078125
trial: 8
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 5.0
  objective: 95.52101119802349
  error: 0.18937980199472482
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 0.06651094817867438
    pos_max_cm: 2.6502297109522797
    pos_std_mm: 2.8430330499065106
    ori_mean: 0.012197350088606023
    ori_max: 0.03077015813572988
    ori_std: 0.004718017733722559
    energy_thrusters: 31215.6713395067
    energy_joints: 4480.937664870359
    saturated_fraction_thrusters: 0.0442
    saturated_fraction_joints: 0.08129375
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
- controller=smc
- scenario=paper
reproduce: python -m benchmarks.run controller=smc scenario=paper '+controller.gain_sets.tuned={kp:2.151,kd:14.93,ks:2.49}'
  controller.gain_set=tuned
study:
  name: aiauv-smc-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: cf702d59c3a5e48df639911f8b016696d06b4104acfabc1033ce608fb901c961
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 4111de4f25684a523d43ff81fe9f163d767e0441
  dirty: false
  config_sha256: 5dcb9be315ae1c353c2bfe4e1fb0edaa5788feef25a8d6c8fd82229999f3e432
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
