# best gains of standard on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=standard plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.93,kd:[[598.3,289.3,366.9,3.09,128.8,32.45],[1425,1398,1792,282.2,664.6,636.4],1.171,4.106,1.552,0.7746],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0]}' controller.gain_set=tuned
controller: standard
gain_sets:
  tuned:
    kp: 18.93
    kd:
    - - 598.3
      - 289.3
      - 366.9
      - 3.09
      - 128.8
      - 32.45
    - - 1425.0
      - 1398.0
      - 1792.0
      - 282.2
      - 664.6
      - 636.4
    - 1.171
    - 4.106
    - 1.552
    - 0.7746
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
feasible: true
objective:
  value: 0.43149041149381445
  error: 0.43149041149381445
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.6891125246882414
  pos_max_cm: 0.7134081075317861
  pos_std_mm: 0.10440589017261181
  ori_mean: 0.6592710786674779
  ori_max: 0.661931698910427
  ori_std: 0.0025586042886234115
  energy_thrusters: 8512.813023432038
  energy_joints: 365.3534875382163
  pos_rate: 3.298187510014408e-05
  saturated_fraction_thrusters: 0.0027125
  saturated_fraction_joints: 0.25265
trial: 14
searched:
  kp: 18.93
  kd_scale: 1.411
paper_gains:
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
  objective: 1.0
  error: 1.0
  feasible: true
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
  - 0.1
  - 20.0
  kd_scale:
  - 0.1
  - 10.0
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=standard
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=standard plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.93,kd:[[598.3,289.3,366.9,3.09,128.8,32.45],[1425,1398,1792,282.2,664.6,636.4],1.171,4.106,1.552,0.7746],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0]}'
  controller.gain_set=tuned
study:
  name: uvms-standard-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 38baf6c267e171ab4892a958fb4c2515ca64c5f41e82439aa2c12db078bcd3ec
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: 35b4eb389c9da045119d092c83bae082e8b5236ab3fb0d857ead66380fb88fc2
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
