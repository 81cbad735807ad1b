# best gains of hydrodynamic on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=hydrodynamic plant=space scenario=space '+controller.gain_sets.tuned={kp:0.4641,kd:[[20890,16190,15810,149.4,9584,8017],[588200,590500,592700,32.7,121,8.721],431500,166000,9811,1.537e+06,520.1,37.24],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0,0,0]}' controller.gain_set=tuned
controller: hydrodynamic
gain_sets:
  tuned:
    kp: 0.4641
    kd:
    - - 20890.0
      - 16190.0
      - 15810.0
      - 149.4
      - 9584.0
      - 8017.0
    - - 588200.0
      - 590500.0
      - 592700.0
      - 32.7
      - 121.0
      - 8.721
    - 431500.0
    - 166000.0
    - 9811.0
    - 1537000.0
    - 520.1
    - 37.24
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
feasible: true
objective:
  value: 0.5925020457439981
  error: 0.5925020457439981
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 1.2841501926648662
  pos_max_cm: 4.197950224605354
  pos_std_mm: 11.092536159380462
  ori_mean: 0.03373158242673697
  ori_max: 0.05641689880049089
  ori_std: 0.00825775407874028
  energy_thrusters: 327844.3177066791
  energy_joints: 1022.2017588210443
  pos_rate: 0.04024359409961244
  saturated_fraction_thrusters: 0.2594416666666667
  saturated_fraction_joints: 0.0018416666666666666
trial: 24
searched:
  kp: 0.4641
  kd_scale: 2.271
paper_gains:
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
  objective: 1.0
  error: 1.0
  feasible: true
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
  - 20.0
  kd_scale:
  - 0.1
  - 10.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=hydrodynamic
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=hydrodynamic plant=space scenario=space '+controller.gain_sets.tuned={kp:0.4641,kd:[[20890,16190,15810,149.4,9584,8017],[588200,590500,592700,32.7,121,8.721],431500,166000,9811,1.537e+06,520.1,37.24],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0,0,0]}'
  controller.gain_set=tuned
study:
  name: space-hydrodynamic-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: ac9728865f2eee5dc39dd66a644892b6f5f3bbb6a55a7bb88230ba4f45fa5176
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 5605a686db4c857fb1774b354b61f8f677a9d838e978ec7c78009844a66a82ae
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
