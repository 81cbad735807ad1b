# best gains of smc on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=smc plant=space scenario=space '+controller.gain_sets.tuned={kp:27.91,kd:[[81.28,63.02,61.26,0.5808,37.28,31.22],[2291,2303,2303,0.1272,0.4706,0.03393],1679,647.9,38.11,5949,2.026,0.1455],ks:[[23.57,18.24,17.83,0.1681,10.87,9.051],[664.2,667.3,668.3,0.0368,0.1363,0.00984],487.9,187.6,11.07,1732,0.5873,0.04213]}' controller.gain_set=tuned
controller: smc
gain_sets:
  tuned:
    kp: 27.91
    kd:
    - - 81.28
      - 63.02
      - 61.26
      - 0.5808
      - 37.28
      - 31.22
    - - 2291.0
      - 2303.0
      - 2303.0
      - 0.1272
      - 0.4706
      - 0.03393
    - 1679.0
    - 647.9
    - 38.11
    - 5949.0
    - 2.026
    - 0.1455
    ks:
    - - 23.57
      - 18.24
      - 17.83
      - 0.1681
      - 10.87
      - 9.051
    - - 664.2
      - 667.3
      - 668.3
      - 0.0368
      - 0.1363
      - 0.00984
    - 487.9
    - 187.6
    - 11.07
    - 1732.0
    - 0.5873
    - 0.04213
feasible: false
objective:
  value: 61.680319059976824
  error: 1.5227234410653985
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.8555281092216035
  pos_max_cm: 3.471163392054471
  pos_std_mm: 10.226550899303096
  ori_mean: 0.11444669311887419
  ori_max: 0.12054568380656733
  ori_std: 0.0032560105482470495
  energy_thrusters: 1027352.0037907684
  energy_joints: 9666.738032767196
  pos_rate: -0.28172808779831415
  saturated_fraction_thrusters: 0.8245833333333333
  saturated_fraction_joints: 0.0020666666666666667
trial: 28
searched:
  kp: 27.91
  kd_scale: 0.589
  ks_scale: 0.1025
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
  objective: 1769.972628470326
  error: 6.249952730313332
  feasible: false
  metrics:
    status: ok
    pos_mean_cm: 3.037781979991457
    pos_max_cm: 21.53738135358468
    pos_std_mm: 58.65109263771007
    ori_mean: 0.47511977494609603
    ori_max: 0.6970946561284034
    ori_std: 0.15382487809283252
    energy_thrusters: 1192608.8351308336
    energy_joints: 228621.04446744366
    pos_rate: -0.08527283696555
    saturated_fraction_thrusters: 0.993125
    saturated_fraction_joints: 0.6871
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
- controller=smc
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=smc plant=space scenario=space '+controller.gain_sets.tuned={kp:27.91,kd:[[81.28,63.02,61.26,0.5808,37.28,31.22],[2291,2303,2303,0.1272,0.4706,0.03393],1679,647.9,38.11,5949,2.026,0.1455],ks:[[23.57,18.24,17.83,0.1681,10.87,9.051],[664.2,667.3,668.3,0.0368,0.1363,0.00984],487.9,187.6,11.07,1732,0.5873,0.04213]}'
  controller.gain_set=tuned
study:
  name: space-smc-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 01697dc24a12fb23a64aaa98b38636db679823c3dcf208702a69367b81e7e8eb
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 018c95d8c988fbacd547babf91c0a073557c192bd34c417f5afe27aa0ae9464d
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
