# best gains of osc on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc scenario=paper '+controller.gain_sets.tuned={kp:55.03,kd:58.88,ks:0}' controller.gain_set=tuned
controller: osc
gain_sets:
  tuned:
    kp: 55.03
    kd: 58.88
    ks: 0.0
feasible: true
objective:
  value: 0.5173092421132048
  error: 0.5173092421132048
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.6590735916554644
  pos_max_cm: 0.7265642137196818
  pos_std_mm: 0.36191825796394045
  ori_mean: 0.02349730289842542
  ori_max: 0.023926895736716528
  ori_std: 0.00023480480050817025
  energy_thrusters: 6779.808629434222
  energy_joints: 491.4736034582192
  pos_rate: -0.003316551645469663
  saturated_fraction_thrusters: 0.009571428571428571
  saturated_fraction_joints: 0.0056
trial: 17
searched:
  kp: 55.03
  kd: 58.88
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 196.32109882601324
  error: 2.5538981233327154
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 3.8631524694660144
    pos_max_cm: 5.270075324889773
    pos_std_mm: 4.601518917270585
    ori_mean: 0.1034673868098043
    ori_max: 0.12425118800994947
    ori_std: 0.013982673091142319
    energy_thrusters: 44768.33395157359
    energy_joints: 3019.904418047717
    pos_rate: 0.004110525753451486
    saturated_fraction_thrusters: 0.16212142857142858
    saturated_fraction_joints: 0.1402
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
  - 1.0
  - 100.0
  kd:
  - 0.63
  - 63.0
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=osc
- scenario=paper
reproduce: python -m benchmarks.run controller=osc scenario=paper '+controller.gain_sets.tuned={kp:55.03,kd:58.88,ks:0}'
  controller.gain_set=tuned
study:
  name: aiauv-osc-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 5f19bcea3ca376ba664354fbe10d1c34b394d46054d0bf86f609393116fcd2db
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: fc87c3000ce2c2d07ebae80ef26e4854ebe10b99
  dirty: false
  config_sha256: 766463fb1b9a97b72c2b7be79fe77798d0ac03e107148af4f1b7f93f9b8cbba3
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
