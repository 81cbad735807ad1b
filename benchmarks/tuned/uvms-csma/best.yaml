# best gains of csma on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=csma plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.3,kd:[[2.403,1.166,1.476,0.01245,0.5185,0.1306],[5.715,5.64,7.192,1.132,2.676,2.562],0.004731,0.01654,0.006245,0.003115],ks:[[15.05,7.285,9.23,0.07782,3.238,0.8151],[35.78,35.22,44.87,7.086,16.76,16.05],0.02954,0.1035,0.03905,0.01945]}' controller.gain_set=tuned
controller: csma
gain_sets:
  tuned:
    kp: 18.3
    kd:
    - - 2.403
      - 1.166
      - 1.476
      - 0.01245
      - 0.5185
      - 0.1306
    - - 5.715
      - 5.64
      - 7.192
      - 1.132
      - 2.676
      - 2.562
    - 0.004731
    - 0.01654
    - 0.006245
    - 0.003115
    ks:
    - - 15.05
      - 7.285
      - 9.23
      - 0.07782
      - 3.238
      - 0.8151
    - - 35.78
      - 35.22
      - 44.87
      - 7.086
      - 16.76
      - 16.05
    - 0.02954
    - 0.1035
    - 0.03905
    - 0.01945
feasible: true
objective:
  value: 0.4099585442679258
  error: 0.4099585442679258
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.23675914928908698
  pos_max_cm: 0.6820997194882319
  pos_std_mm: 2.205210637341641
  ori_mean: 0.7299290780379457
  ori_max: 0.733008738107415
  ori_std: 0.004096908975399032
  energy_thrusters: 24877.736428561842
  energy_joints: 219.10472110625454
  pos_rate: -0.0033024836455424764
  saturated_fraction_thrusters: 0.0001875
  saturated_fraction_joints: 0.2488125
trial: 22
searched:
  kp: 18.3
  kd_scale: 0.3785
  ks_scale: 1.42
paper_gains:
  gain_set: uvms
  gains:
    kp: 3
    kd:
    - - 6.35
      - 3.08
      - 3.9
      - 0.0329
      - 1.37
      - 0.345
    - - 15.1
      - 14.9
      - 19
      - 2.99
      - 7.07
      - 6.77
    - 0.0125
    - 0.0437
    - 0.0165
    - 0.00823
    ks:
    - - 10.6
      - 5.13
      - 6.5
      - 0.0548
      - 2.28
      - 0.574
    - - 25.2
      - 24.8
      - 31.6
      - 4.99
      - 11.8
      - 11.3
    - 0.0208
    - 0.0729
    - 0.0275
    - 0.0137
  objective: 0.707440803833478
  error: 0.707440803833478
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 1.8410665079436161
    pos_max_cm: 3.5299686018750895
    pos_std_mm: 9.439438509674773
    ori_mean: 0.9046731761134104
    ori_max: 0.9137248710139876
    ori_std: 0.007962894569363825
    energy_thrusters: 10273.097445174659
    energy_joints: 72.33577848502028
    pos_rate: 0.0034210273529249736
    saturated_fraction_thrusters: 0.0
    saturated_fraction_joints: 0.0011
reference:
  law: standard
  gain_set: uvms
  gains:
    kp: 1.2
    kd:
    - - 424
      - 205
      - 260
      - 2.19
      - 91.3
      - 23
    - - 1010
      - 991
      - 1270
      - 200
      - 471
      - 451
    - 0.83
    - 2.91
    - 1.1
    - 0.549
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
  metrics:
    status: ok
    pos_mean_cm: 3.8819042607908765
    pos_max_cm: 4.84413305461314
    pos_std_mm: 6.70675112487141
    ori_mean: 0.9617913724837046
    ori_max: 0.9999353192915592
    ori_std: 0.05629425699000055
    energy_thrusters: 31517.91631219449
    energy_joints: 336.38473132764335
    pos_rate: -0.028091818444366055
    saturated_fraction_thrusters: 0.0296625
    saturated_fraction_joints: 0.2388875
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
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=csma
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=csma plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.3,kd:[[2.403,1.166,1.476,0.01245,0.5185,0.1306],[5.715,5.64,7.192,1.132,2.676,2.562],0.004731,0.01654,0.006245,0.003115],ks:[[15.05,7.285,9.23,0.07782,3.238,0.8151],[35.78,35.22,44.87,7.086,16.76,16.05],0.02954,0.1035,0.03905,0.01945]}'
  controller.gain_set=tuned
study:
  name: uvms-csma-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 57ee7ee52074a7ee2f2f82f2c08c76d297e9f06c38485cdf60250ae6385ea6bf
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 8be74e512554a5facd8c3f43f37b805df5939c79c7529bb2023128274e3e1250
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
