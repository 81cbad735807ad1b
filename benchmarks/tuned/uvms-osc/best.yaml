# best gains of osc on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:8.48,kd:5.277,ks:0}' controller.gain_set=tuned
controller: osc
gain_sets:
  tuned:
    kp: 8.48
    kd: 5.277
    ks: 0.0
feasible: true
objective:
  value: 1.1251590559237334
  error: 1.1251590559237334
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 6.094827052538421
  pos_max_cm: 7.977528765503374
  pos_std_mm: 9.549070405325203
  ori_mean: 0.654265280779732
  ori_max: 0.6553176722101456
  ori_std: 0.0008789917149032526
  energy_thrusters: 10320.675774564785
  energy_joints: 11.908894839085763
  pos_rate: 0.0002322323929535706
  saturated_fraction_thrusters: 0.00894375
  saturated_fraction_joints: 0.0023125
trial: 22
searched:
  kp: 8.48
  kd: 5.277
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 1.143562984793358
  error: 1.143562984793358
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 6.194526415308537
    pos_max_cm: 8.574385280869121
    pos_std_mm: 12.57296068346709
    ori_mean: 0.6649649699932753
    ori_max: 0.6659355420804293
    ori_std: 0.0008125592279967114
    energy_thrusters: 10454.677150156134
    energy_joints: 10.96349493876893
    pos_rate: 0.000334144496095977
    saturated_fraction_thrusters: 0.00891875
    saturated_fraction_joints: 0.0021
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
  - 1.0
  - 100.0
  kd:
  - 0.63
  - 63.0
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=osc
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=osc plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:8.48,kd:5.277,ks:0}'
  controller.gain_set=tuned
study:
  name: uvms-osc-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 671a919b4536118badaf48ef4e0ae8ff9921b2f8f8d173b2ac0f56ff79b0a912
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 93e08d9368d60e3702aa2b9b830420f9d0c770a6
  dirty: false
  config_sha256: 78651d760cbdbe060f026c1ae8653e2de1312c514c50fe12a6d5e5fece3e525f
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
