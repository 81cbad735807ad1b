# best gains of osc on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc plant=space scenario=space '+controller.gain_sets.tuned={kp:79.83,kd:59.45,ks:0}' controller.gain_set=tuned
controller: osc
gain_sets:
  tuned:
    kp: 79.83
    kd: 59.45
    ks: 0.0
feasible: true
objective:
  value: 0.8715728288910058
  error: 0.8715728288910058
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 2.119868270761764
  pos_max_cm: 7.944846724093703
  pos_std_mm: 23.163430333901776
  ori_mean: 0.046997942037473484
  ori_max: 0.09953415175280139
  ori_std: 0.02195272383846823
  energy_thrusters: 566043.3963876147
  energy_joints: 1655.3872087377836
  pos_rate: 0.0020947397119977216
  saturated_fraction_thrusters: 0.4623083333333333
  saturated_fraction_joints: 0.0038916666666666665
trial: 20
searched:
  kp: 79.83
  kd: 59.45
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 3.0940538518698055
  error: 3.0940538518698055
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 2.9864559529699615
    pos_max_cm: 9.031383130825635
    pos_std_mm: 23.19501719244694
    ori_mean: 0.21837607073827675
    ori_max: 0.23715868348994804
    ori_std: 0.007343208213255101
    energy_thrusters: 595411.8624823107
    energy_joints: 1442.4203301905366
    pos_rate: 0.010767100091067664
    saturated_fraction_thrusters: 0.47135
    saturated_fraction_joints: 0.0021416666666666667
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
  - 1.0
  - 100.0
  kd:
  - 0.63
  - 63.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=osc
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=osc plant=space scenario=space '+controller.gain_sets.tuned={kp:79.83,kd:59.45,ks:0}'
  controller.gain_set=tuned
study:
  name: space-osc-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: 42e74858682d2dbb0c6ba6f5aa84af8e701a82c063845ea2ca62bbcfb5d670cf
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 0ef78536334ff1f1c223224c30feb8fef5ab4c72
  dirty: false
  config_sha256: aa39f889e132b49d7657bb34febd6c218cef6a84077070aa9087922123909544
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
