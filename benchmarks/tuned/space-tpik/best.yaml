# best gains of tpik on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=tpik plant=space scenario=space '+controller.gain_sets.tuned={kp:1.915,kd:4.937,ks:0,ki:48.54,dls_damping:0.006604}' controller.gain_set=tuned
controller: tpik
gain_sets:
  tuned:
    kp: 1.915
    kd: 4.937
    ks: 0.0
    ki: 48.54
    dls_damping: 0.006604
feasible: true
objective:
  value: 0.006935227370613672
  error: 0.006935227370613672
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.01332435632671522
  pos_max_cm: 0.13411046002627605
  pos_std_mm: 0.17505250034734682
  ori_mean: 0.00041420408549447835
  ori_max: 0.010473648706124319
  ori_std: 0.0013677226307450315
  energy_thrusters: 133661.84878592374
  energy_joints: 1348.2599560022977
  pos_rate: 0.05529643304810468
  saturated_fraction_thrusters: 0.099625
  saturated_fraction_joints: 0.0019166666666666666
trial: 25
searched:
  kp: 1.915
  kd: 4.937
  ki: 48.54
  dls_damping: 0.006604
paper_gains:
  gain_set: paper
  gains:
    kp: 1.0
    kd: 5.0
    ks: 0.0
    ki: 5.0
    dls_damping: 0.05
  objective: 0.06654970666986831
  error: 0.06654970666986831
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 0.15800956334012767
    pos_max_cm: 0.32045466421816743
    pos_std_mm: 0.7955631422956556
    ori_mean: 0.0036323360779468876
    ori_max: 0.043936473706766246
    ori_std: 0.007717714382763
    energy_thrusters: 66120.17871683824
    energy_joints: 822.0528493272167
    pos_rate: 0.0536773517824536
    saturated_fraction_thrusters: 0.03435
    saturated_fraction_joints: 0.0004333333333333333
reference:
  law: standard
  gain_set: space
  gains:
    kp: 1.2
    kd:
    - - 9200
      - 7130
      - 6960
      - 65.8
      - 4220
      - 3530
    - - 259000
      - 260000
      - 261000
      - 14.4
      - 53.3
      - 3.84
    - 190000
    - 73100
    - 4320
    - 677000
    - 229
    - 16.4
    ks:
    - - 0
      - 0
      - 0
      - 0
      - 0
      - 0
    - - 0
      - 0
      - 0
      - 0
      - 0
      - 0
    - 0
    - 0
    - 0
    - 0
    - 0
    - 0
  metrics:
    status: ok
    pos_mean_cm: 3.5907886765571226
    pos_max_cm: 14.215998906721698
    pos_std_mm: 44.01492620816344
    ori_mean: 0.04076912155988879
    ori_max: 0.10313292865744637
    ori_std: 0.026352667709219898
    energy_thrusters: 614127.0900310157
    energy_joints: 1458.5162070977499
    pos_rate: 0.05027332880481503
    saturated_fraction_thrusters: 0.5004083333333333
    saturated_fraction_joints: 0.003258333333333333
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
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=tpik
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=tpik plant=space scenario=space '+controller.gain_sets.tuned={kp:1.915,kd:4.937,ks:0,ki:48.54,dls_damping:0.006604}'
  controller.gain_set=tuned
study:
  name: space-tpik-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: cffdc1e9473bcad22a13200c92024c1678b1d185397bdcb0390c927cc8cc4a1a
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 6a9a629a0c5c83666684332b1606841e252fb817
  dirty: false
  config_sha256: 10eee7b678bd16c9b0ba7b50dca521195e7f442023fac71cdaa7967f9526d2f8
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
