# best gains of osc_successive on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc_successive plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:98.19,kd:54.85,ks:0}' controller.gain_set=tuned
controller: osc_successive
gain_sets:
  tuned:
    kp: 98.19
    kd: 54.85
    ks: 0.0
feasible: true
objective:
  value: 1.99888041553531
  error: 1.99888041553531
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 12.450528800087964
  pos_max_cm: 15.681340834067589
  pos_std_mm: 13.541396212905282
  ori_mean: 0.7602343090991276
  ori_max: 0.7728377075431194
  ori_std: 0.005511756059848679
  energy_thrusters: 9125.042456309633
  energy_joints: 76.0278020439767
  pos_rate: -0.00047159210057274247
  saturated_fraction_thrusters: 7.5e-05
  saturated_fraction_joints: 0.2498375
trial: 13
searched:
  kp: 98.19
  kd: 54.85
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 3.1903397073488486
  error: 3.1903397073488486
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 22.203868839397778
    pos_max_cm: 29.247572353742136
    pos_std_mm: 39.43331664523891
    ori_mean: 0.635590249133317
    ori_max: 0.637572172726483
    ori_std: 0.0014544415331699848
    energy_thrusters: 10146.860783087594
    energy_joints: 8.856915559936985
    pos_rate: -0.0001851154531696577
    saturated_fraction_thrusters: 0.00769375
    saturated_fraction_joints: 0.0028375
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
- controller=osc_successive
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=osc_successive plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:98.19,kd:54.85,ks:0}'
  controller.gain_set=tuned
study:
  name: uvms-osc_successive-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 628ec966a6411c934eebbe1b2fef51f09eb5a5fbe63f6364c36709e0ccc67aa9
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: e2decfd0fa0f7f3429603ef4d346d6d6994b5b12
  dirty: false
  config_sha256: 33dbc7e4e4fd0959cda201173bd40573492e4acd7adf99e8e2f149b942ba059c
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
