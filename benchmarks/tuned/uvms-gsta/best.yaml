# best gains of gsta on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=gsta plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:7.46,k2:20.06,k3:0.1136}' controller.gain_set=tuned
controller: gsta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 7.46
    k2: 20.06
    k3: 0.1136
feasible: true
objective:
  value: 0.16101606755383227
  error: 0.16101606755383227
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 1.016845019211908
  pos_max_cm: 4.8186793722338415
  pos_std_mm: 8.372122755321172
  ori_mean: 0.05779138536120958
  ori_max: 0.1654499449282067
  ori_std: 0.026794048854821017
  energy_thrusters: 11458.158848315179
  energy_joints: 108.67781717206617
  pos_rate: 0.08786615878050061
  saturated_fraction_thrusters: 0.00634375
  saturated_fraction_joints: 0.2325375
trial: 26
searched:
  k1: 7.46
  k2: 20.06
  k3: 0.1136
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.2
  objective: 0.5404921788970727
  error: 0.5404921788970727
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 3.8963234479526667
    pos_max_cm: 6.6845554134858345
    pos_std_mm: 16.581852220673966
    ori_mean: 0.07431751880606553
    ori_max: 0.15178456570563315
    ori_std: 0.04038689604050549
    energy_thrusters: 10250.719626787772
    energy_joints: 206.13606804294187
    pos_rate: 0.09654573610425486
    saturated_fraction_thrusters: 0.00343125
    saturated_fraction_joints: 0.1878375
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
  k1:
  - 0.8
  - 80.0
  k2:
  - 0.4
  - 40.0
  k3:
  - 0.02
  - 2.0
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=gsta
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=gsta plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:7.46,k2:20.06,k3:0.1136}'
  controller.gain_set=tuned
study:
  name: uvms-gsta-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: a6c1e3210351d8c4dbf8449ea2f0cc9d198d0c52aa4d120dc62345680a1c857f
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: db7fd53ce945c536e7faf0ff3a02a58a5b091b4c
  dirty: false
  config_sha256: d8282e38d2a1de23ac80b4ea1bbc0b355dd63e121abaa0c4c54bd414a39eb9f6
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
