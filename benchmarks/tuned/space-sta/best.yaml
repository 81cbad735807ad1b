# best gains of sta on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=sta plant=space scenario=space '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:49.75,k2:26.8,k3:0}' controller.gain_set=tuned
controller: sta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 49.75
    k2: 26.8
    k3: 0.0
feasible: true
objective:
  value: 0.0030031416063497473
  error: 0.0030031416063497473
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.008325014200614453
  pos_max_cm: 0.03572078247084091
  pos_std_mm: 0.09154982329540289
  ori_mean: 0.00015035028603508952
  ori_max: 0.0005306083620909332
  ori_std: 0.00011191022883048519
  energy_thrusters: 283474.8210182063
  energy_joints: 620.4619309033652
  pos_rate: -0.015235307066504996
  saturated_fraction_thrusters: 0.1959
  saturated_fraction_joints: 0.0
trial: 29
searched:
  k1: 49.75
  k2: 26.8
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.0
  objective: 0.3404538723226681
  error: 0.3404538723226681
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 1.3158888519001313
    pos_max_cm: 3.574990951549399
    pos_std_mm: 8.486052951813411
    ori_mean: 0.012819662573472163
    ori_max: 0.05437029823331855
    ori_std: 0.01584794299775638
    energy_thrusters: 296138.80901366647
    energy_joints: 385.45411404928484
    pos_rate: 0.12675583415424543
    saturated_fraction_thrusters: 0.19851666666666667
    saturated_fraction_joints: 0.0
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
  k1:
  - 0.8
  - 80.0
  k2:
  - 0.4
  - 40.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=sta
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=sta plant=space scenario=space '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:49.75,k2:26.8,k3:0}'
  controller.gain_set=tuned
study:
  name: space-sta-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: cdb3a5252795e0ce915dd66d93749b9c71fb6e7f178f5d9b74c90b55877c8174
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 0df90cfee91e356bb8064e133902f9baac2fb558
  dirty: false
  config_sha256: 153807a3d7959f2298f5751b720ff7be6a1db66a17bbe31fc89c68a390297cc5
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
