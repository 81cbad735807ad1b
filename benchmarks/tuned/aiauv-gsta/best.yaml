# best gains of gsta on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=gsta scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:7.568,k2:2.137,k3:1.991}' controller.gain_set=tuned
controller: gsta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 7.568
    k2: 2.137
    k3: 1.991
feasible: true
objective:
  value: 0.004405246636023087
  error: 0.004405246636023087
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.0068518837330155975
  pos_max_cm: 0.03694173750231579
  pos_std_mm: 0.09665947854289422
  ori_mean: 0.00017459850974871127
  ori_max: 0.0008170964363431157
  ori_std: 0.00021268906392143123
  energy_thrusters: 8251.526485647342
  energy_joints: 825.2089512290847
  pos_rate: -0.05407611391855986
  saturated_fraction_thrusters: 0.0032357142857142858
  saturated_fraction_joints: 0.0070625
trial: 14
searched:
  k1: 7.568
  k2: 2.137
  k3: 1.991
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.2
  objective: 0.01128481027564358
  error: 0.01128481027564358
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 0.02632250540464082
    pos_max_cm: 0.4299666669048773
    pos_std_mm: 0.8490525880710915
    ori_mean: 0.0002668436012861515
    ori_max: 0.0024228416027262858
    ori_std: 0.0006489970386787678
    energy_thrusters: 8986.99086066338
    energy_joints: 884.4821123760203
    pos_rate: 0.6061111924269502
    saturated_fraction_thrusters: 0.004164285714285714
    saturated_fraction_joints: 0.01045625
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
  k3:
  - 0.02
  - 2.0
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=gsta
- scenario=paper
reproduce: python -m benchmarks.run controller=gsta scenario=paper '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:7.568,k2:2.137,k3:1.991}'
  controller.gain_set=tuned
study:
  name: aiauv-gsta-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: e4ca80cd9f250501ebd8721319592e6cb99841e853bd2edd42c55307c5f2bc5d
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 45a418233ec3126a0cbd3badb0efd155256847ccde6fe788a834a84c60e27f3d
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
