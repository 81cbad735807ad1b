# best gains of tpik on uvms (uvms), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=tpik plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:1.306,kd:1.349,ks:0,ki:4,dls_damping:0.1172}' controller.gain_set=tuned
controller: tpik
gain_sets:
  tuned:
    kp: 1.306
    kd: 1.349
    ks: 0.0
    ki: 4.0
    dls_damping: 0.1172
feasible: true
objective:
  value: 0.5844151592285975
  error: 0.5844151592285975
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 1.667175140703137
  pos_max_cm: 2.484508965106318
  pos_std_mm: 2.7998772427252923
  ori_mean: 0.7111069766834657
  ori_max: 0.7169917866292684
  ori_std: 0.0015217263705750877
  energy_thrusters: 10763.217311468066
  energy_joints: 7.121682292072385
  pos_rate: 0.018364723416633748
  saturated_fraction_thrusters: 0.007875
  saturated_fraction_joints: 0.16675
trial: 23
searched:
  kp: 1.306
  kd: 1.349
  ki: 4.0
  dls_damping: 0.1172
paper_gains:
  gain_set: paper
  gains:
    kp: 1.0
    kd: 5.0
    ks: 0.0
    ki: 5.0
    dls_damping: 0.05
  objective: 3.9895422466488633
  error: 3.9895422466488633
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 27.391221750136264
    pos_max_cm: 32.51490150336483
    pos_std_mm: 28.942602581602028
    ori_mean: 0.8876895106666768
    ori_max: 0.9352884889682502
    ori_std: 0.02206498791667247
    energy_thrusters: 8211.712765109209
    energy_joints: 44.41291618788948
    pos_rate: -0.006727022982341213
    saturated_fraction_thrusters: 0.0011875
    saturated_fraction_joints: 0.2180625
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
  - 10.0
  kd:
  - 0.5
  - 50.0
  ki:
  - 0.5
  - 50.0
  dls_damping:
  - 0.001
  - 0.5
plant: uvms
scenario:
  name: uvms
  duration: 20.0
  transient: 5.0
overrides:
- controller=tpik
- plant=uvms
- scenario=uvms
reproduce: python -m benchmarks.run controller=tpik plant=uvms scenario=uvms '+controller.gain_sets.tuned={kp:1.306,kd:1.349,ks:0,ki:4,dls_damping:0.1172}'
  controller.gain_set=tuned
study:
  name: uvms-tpik-uvms
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: c78d938f040d47ac75462374da029f835bebfda69b9a078a04fc2a47ed1c0301
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 0d4e829ad3f03fed01698fc975def4cb5e027ead
  dirty: false
  config_sha256: c6c37fea0165bd3299f590e3efcf116cbf063587e3cfdf9714f46225244816b5
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
