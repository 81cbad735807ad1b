# best gains of hydrodynamic on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=hydrodynamic scenario=paper '+controller.gain_sets.tuned={kp:0.6459,kd:596,ks:0}' controller.gain_set=tuned
controller: hydrodynamic
gain_sets:
  tuned:
    kp: 0.6459
    kd: 596.0
    ks: 0.0
feasible: true
objective:
  value: 0.39280390696632084
  error: 0.39280390696632084
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.5272788336516288
  pos_max_cm: 1.203818159323277
  pos_std_mm: 1.818469583159356
  ori_mean: 0.017290048865813337
  ori_max: 0.01842125735827987
  ori_std: 0.0006450947455518671
  energy_thrusters: 7857.619740394507
  energy_joints: 1014.2119606727562
  saturated_fraction_thrusters: 0.002707142857142857
  saturated_fraction_joints: 0.00140625
trial: 22
paper_gains:
  gain_set: paper
  gains:
    kp: 1.2
    kd: 200.0
    ks: 0.0
  objective: 189.8210146974449
  error: 2.3935722088530635
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 5.419634322909837
    pos_max_cm: 23.98157687535519
    pos_std_mm: 72.9491784104505
    ori_mean: 0.05996294397378062
    ori_max: 0.2714801801473037
    ori_std: 0.06946998782324157
    energy_thrusters: 50876.94787757315
    energy_joints: 3741.801101891026
    saturated_fraction_thrusters: 0.14247142857142858
    saturated_fraction_joints: 0.1280625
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
- controller=hydrodynamic
- scenario=paper
reproduce: python -m benchmarks.run controller=hydrodynamic scenario=paper '+controller.gain_sets.tuned={kp:0.6459,kd:596,ks:0}'
  controller.gain_set=tuned
study:
  name: aiauv-hydrodynamic-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 92343834c8e63ca3208b9edc4d7ef83ccf44b5fad8e977648b433703900ed6ee
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 4111de4f25684a523d43ff81fe9f163d767e0441
  dirty: false
  config_sha256: bdbf41dc5113b59ca79330055a64a14495f107e98c2fb6e1645c2b9aa9207e99
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
