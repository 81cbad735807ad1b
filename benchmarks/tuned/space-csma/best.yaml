# best gains of csma on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=csma plant=space scenario=space '+controller.gain_sets.tuned={kp:20.94,kd:[[202.4,157,152.6,1.446,92.86,77.75],[5707,5736,5736,0.3169,1.172,0.0845],4181,1614,94.91,14820,5.046,0.3623],ks:[[24.29,18.8,18.37,0.1732,11.19,9.324],[684.3,687.5,688.5,0.03791,0.1404,0.01014],502.7,193.2,11.4,1785,0.6051,0.0434]}' controller.gain_set=tuned
controller: csma
gain_sets:
  tuned:
    kp: 20.94
    kd:
    - - 202.4
      - 157.0
      - 152.6
      - 1.446
      - 92.86
      - 77.75
    - - 5707.0
      - 5736.0
      - 5736.0
      - 0.3169
      - 1.172
      - 0.0845
    - 4181.0
    - 1614.0
    - 94.91
    - 14820.0
    - 5.046
    - 0.3623
    ks:
    - - 24.29
      - 18.8
      - 18.37
      - 0.1732
      - 11.19
      - 9.324
    - - 684.3
      - 687.5
      - 688.5
      - 0.03791
      - 0.1404
      - 0.01014
    - 502.7
    - 193.2
    - 11.4
    - 1785.0
    - 0.6051
    - 0.0434
feasible: true
objective:
  value: 1.3761120001140652
  error: 1.3761120001140652
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 3.4926130842746232
  pos_max_cm: 15.046956257219463
  pos_std_mm: 48.15327157496708
  ori_mean: 0.07255129999093267
  ori_max: 0.10500495618728653
  ori_std: 0.01362815501273598
  energy_thrusters: 699587.3167144781
  energy_joints: 1617.0283739069944
  pos_rate: 0.17747957057709624
  saturated_fraction_thrusters: 0.5609333333333333
  saturated_fraction_joints: 0.0033083333333333333
trial: 22
searched:
  kp: 20.94
  kd_scale: 1.467
  ks_scale: 0.1056
paper_gains:
  gain_set: space
  gains:
    kp: 3
    kd:
    - - 138
      - 107
      - 104
      - 0.986
      - 63.3
      - 53
    - - 3890
      - 3910
      - 3910
      - 0.216
      - 0.799
      - 0.0576
    - 2850
    - 1100
    - 64.7
    - 10100
    - 3.44
    - 0.247
    ks:
    - - 230
      - 178
      - 174
      - 1.64
      - 106
      - 88.3
    - - 6480
      - 6510
      - 6520
      - 0.359
      - 1.33
      - 0.096
    - 4760
    - 1830
    - 108
    - 16900
    - 5.73
    - 0.411
  objective: 88.42284960206767
  error: 2.8505299908681043
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 1.811977687488128
    pos_max_cm: 12.599354946749017
    pos_std_mm: 36.86474872220878
    ori_mean: 0.21185436248957537
    ori_max: 0.5346218509790309
    ori_std: 0.11887519113656014
    energy_thrusters: 861413.6701187455
    energy_joints: 14681.445765133602
    pos_rate: 0.08855681097618454
    saturated_fraction_thrusters: 0.7085333333333333
    saturated_fraction_joints: 0.005316666666666667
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
  - 0.3
  - 30.0
  kd_scale:
  - 0.1
  - 10.0
  ks_scale:
  - 0.1
  - 10.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=csma
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=csma plant=space scenario=space '+controller.gain_sets.tuned={kp:20.94,kd:[[202.4,157,152.6,1.446,92.86,77.75],[5707,5736,5736,0.3169,1.172,0.0845],4181,1614,94.91,14820,5.046,0.3623],ks:[[24.29,18.8,18.37,0.1732,11.19,9.324],[684.3,687.5,688.5,0.03791,0.1404,0.01014],502.7,193.2,11.4,1785,0.6051,0.0434]}'
  controller.gain_set=tuned
study:
  name: space-csma-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: b45901eab6f59efffaec3a8c08cd5d404498d8d4efd84a75c651f8462c68d7ad
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 8df597f52069cff62ee2ce13a4caca92c512929d1a3f7e385ccce9a71b11ddc6
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
