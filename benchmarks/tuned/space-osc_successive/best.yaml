# best gains of osc_successive on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc_successive plant=space scenario=space '+controller.gain_sets.tuned={kp:60.3,kd:62.66,ks:0}' controller.gain_set=tuned
controller: osc_successive
gain_sets:
  tuned:
    kp: 60.3
    kd: 62.66
    ks: 0.0
feasible: true
objective:
  value: 0.49726996750713004
  error: 0.49726996750713004
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.36235531421402306
  pos_max_cm: 0.9987135539686357
  pos_std_mm: 2.1256538598500443
  ori_mean: 0.036432407208949524
  ori_max: 0.038125993839839944
  ori_std: 0.0005901541086461801
  energy_thrusters: 524810.6218563834
  energy_joints: 1374.5038818328292
  pos_rate: -0.001974285555935305
  saturated_fraction_thrusters: 0.40665
  saturated_fraction_joints: 0.003033333333333333
trial: 26
searched:
  kp: 60.3
  kd: 62.66
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 2.8366003609115245
  error: 2.8366003609115245
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 1.6198491708604927
    pos_max_cm: 3.022173220149133
    pos_std_mm: 3.853764447822643
    ori_mean: 0.21289995502983675
    ori_max: 0.21407489246019915
    ori_std: 0.0003791896621491872
    energy_thrusters: 504643.755501172
    energy_joints: 1518.5578747384202
    pos_rate: 0.0018688712504405344
    saturated_fraction_thrusters: 0.3657666666666667
    saturated_fraction_joints: 0.00215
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
  - 1.0
  - 100.0
  kd:
  - 0.63
  - 63.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=osc_successive
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=osc_successive plant=space scenario=space '+controller.gain_sets.tuned={kp:60.3,kd:62.66,ks:0}'
  controller.gain_set=tuned
study:
  name: space-osc_successive-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 18f8c98bf3e5a24e231d88c31a669dd8d4d7f37fe3bfe77d87bb80a88caaa656
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 4a7a15fd33dcf6bc93adba6888b3056b45142abe
  dirty: false
  config_sha256: 139daeb90ae9a35cff3eec988aed0b1c4b72f67598dff42b2f68f32e6d958f72
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
