# best gains of hydrodynamic on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=hydrodynamic plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.93,kd:[[598.3,289.3,366.9,3.09,128.8,32.45],[1425,1398,1792,282.2,664.6,636.4],1.171,4.106,1.552,0.7746],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0]}' controller.gain_set=tuned
controller: hydrodynamic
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
  value: 0.42930128948217783
  error: 0.42930128948217783
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.6674583926752988
  pos_max_cm: 0.6933999739118559
  pos_std_mm: 0.12042880196508907
  ori_mean: 0.6604252091800531
  ori_max: 0.6628181332993464
  ori_std: 0.0023649589083220685
  energy_thrusters: 8550.13358565051
  energy_joints: 359.5448352210869
  pos_rate: 0.00010545938131049557
  saturated_fraction_thrusters: 0.002725
  saturated_fraction_joints: 0.2525625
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
  objective: 0.8481768266094822
  error: 0.8481768266094822
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 3.292927668048793
    pos_max_cm: 3.994416022720514
    pos_std_mm: 3.7268985608090226
    ori_mean: 0.8156734109741488
    ori_max: 0.8262799084370431
    ori_std: 0.00725649413764904
    energy_thrusters: 1154.5852732571332
    energy_joints: 323.72819313336583
    pos_rate: 0.0009830026900161204
    saturated_fraction_thrusters: 0.0
    saturated_fraction_joints: 0.2488875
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
- controller=hydrodynamic
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=hydrodynamic plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:18.93,kd:[[598.3,289.3,366.9,3.09,128.8,32.45],[1425,1398,1792,282.2,664.6,636.4],1.171,4.106,1.552,0.7746],ks:[[0,0,0,0,0,0],[0,0,0,0,0,0],0,0,0,0]}'
  controller.gain_set=tuned
study:
  name: uvms-hydrodynamic-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 01f1f469768e6c6bc73ed6e67c1b5f14636f0f55477b999d77b4b3bd6cd216ca
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 380a37364c92508433880bd8d31b94df4aed1563
  dirty: false
  config_sha256: a16f3f7aefb08fe4df7dcc97df0e3c7a11f934306c873f85a46125ddde028914
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
