# best gains of sta on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=sta plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:4.434,k2:33.31,k3:0}' controller.gain_set=tuned
controller: sta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 4.434
    k2: 33.31
    k3: 0.0
feasible: true
objective:
  value: 0.19126875637730562
  error: 0.19126875637730562
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 1.1848920605370026
  pos_max_cm: 4.151510570081282
  pos_std_mm: 8.206903546162247
  ori_mean: 0.07434913425803717
  ori_max: 0.22128943111896074
  ori_std: 0.029259844671518483
  energy_thrusters: 10364.600003927335
  energy_joints: 107.0431402363749
  pos_rate: 0.13660567143965957
  saturated_fraction_thrusters: 0.0054375
  saturated_fraction_joints: 0.231575
trial: 4
searched:
  k1: 4.434
  k2: 33.31
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.0
  objective: 0.6416949204445987
  error: 0.6416949204445987
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 4.440178541295279
    pos_max_cm: 5.148618230882914
    pos_std_mm: 4.2085492367187705
    ori_mean: 0.13424231898936184
    ori_max: 0.14181227231989932
    ori_std: 0.005680999292062936
    energy_thrusters: 8051.894548512091
    energy_joints: 98.68828088183857
    pos_rate: -0.00016185588979513476
    saturated_fraction_thrusters: 0.00068125
    saturated_fraction_joints: 0.2424625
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
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=sta
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=sta plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:4.434,k2:33.31,k3:0}'
  controller.gain_set=tuned
study:
  name: uvms-sta-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: e81c20c2b5efd0e34cfd721437867dc09b22d1fac1d0cba6a8584b35689cb796
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 7476906460f308f73fbdc62458c90643d17005b4
  dirty: false
  config_sha256: a4e3b5557a0a01d02c24274426d169111d2cef18c0296e81f8105630f49389da
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
