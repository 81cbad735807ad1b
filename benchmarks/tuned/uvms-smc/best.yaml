# best gains of smc on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=smc plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:28.73,kd:[[17.68,8.575,10.86,0.09159,3.814,0.9605],[42.04,41.48,52.9,8.324,19.68,18.85],0.0348,0.1217,0.04594,0.02291],ks:[[9.339,4.52,5.726,0.04828,2.009,0.5057],[22.2,21.85,27.84,4.396,10.4,9.955],0.01832,0.06422,0.02423,0.01207]}' controller.gain_set=tuned
controller: smc
gain_sets:
  tuned:
    kp: 28.73
    kd:
    - - 17.68
      - 8.575
      - 10.86
      - 0.09159
      - 3.814
      - 0.9605
    - - 42.04
      - 41.48
      - 52.9
      - 8.324
      - 19.68
      - 18.85
    - 0.0348
    - 0.1217
    - 0.04594
    - 0.02291
    ks:
    - - 9.339
      - 4.52
      - 5.726
      - 0.04828
      - 2.009
      - 0.5057
    - - 22.2
      - 21.85
      - 27.84
      - 4.396
      - 10.4
      - 9.955
    - 0.01832
    - 0.06422
    - 0.02423
    - 0.01207
feasible: true
objective:
  value: 0.479123756050842
  error: 0.479123756050842
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.8380388450082485
  pos_max_cm: 1.1639833845780898
  pos_std_mm: 1.8933330704347948
  ori_mean: 0.7139993599284991
  ori_max: 0.7174400119275331
  ori_std: 0.0037970602371452493
  energy_thrusters: 36895.914136229236
  energy_joints: 211.73490946768166
  pos_rate: 0.0005631445854158035
  saturated_fraction_thrusters: 0.00025625
  saturated_fraction_joints: 0.249775
trial: 23
searched:
  kp: 28.73
  kd_scale: 2.784
  ks_scale: 0.881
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
  objective: 0.7137848820471393
  error: 0.7137848820471393
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 1.8946109310267276
    pos_max_cm: 3.6186354293153826
    pos_std_mm: 9.770448152028308
    ori_mean: 0.9036102206415582
    ori_max: 0.912707094607971
    ori_std: 0.008176779131032392
    energy_thrusters: 26222.413989516877
    energy_joints: 92.86787150032745
    pos_rate: 0.003456482344090419
    saturated_fraction_thrusters: 0.0
    saturated_fraction_joints: 0.0010875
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
- controller=smc
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=smc plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:28.73,kd:[[17.68,8.575,10.86,0.09159,3.814,0.9605],[42.04,41.48,52.9,8.324,19.68,18.85],0.0348,0.1217,0.04594,0.02291],ks:[[9.339,4.52,5.726,0.04828,2.009,0.5057],[22.2,21.85,27.84,4.396,10.4,9.955],0.01832,0.06422,0.02423,0.01207]}'
  controller.gain_set=tuned
study:
  name: uvms-smc-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: a8b88a97e7dfe48395565e3c1ca34928a9ca030292e35bea05dedc3f0f69e29d
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 64120a9b1652c9b291aeb242301bc6fb386dc67efefc99c603972e1b633a8644
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
