# best gains of gsta on space (space), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=gsta plant=space scenario=space '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:56.83,k2:28.3,k3:0.262}' controller.gain_set=tuned
controller: gsta
gain_sets:
  tuned:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 56.83
    k2: 28.3
    k3: 0.262
feasible: true
objective:
  value: 0.0029184484766363846
  error: 0.0029184484766363846
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.006324413139231795
  pos_max_cm: 0.027283137415218928
  pos_std_mm: 0.07001909350249158
  ori_mean: 0.0001661589953401726
  ori_max: 0.0004736037161555161
  ori_std: 8.860810650963868e-05
  energy_thrusters: 287328.27046857163
  energy_joints: 735.36731586378
  pos_rate: 0.015427957489388949
  saturated_fraction_thrusters: 0.19828333333333334
  saturated_fraction_joints: 7.5e-05
trial: 20
searched:
  k1: 56.83
  k2: 28.3
  k3: 0.262
paper_gains:
  gain_set: paper
  gains:
    kp: 3.0
    kd: 3.0
    ks: 0.0
    k1: 8.0
    k2: 4.0
    k3: 0.2
  objective: 0.2893765425392636
  error: 0.2893765425392636
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 1.154904138240742
    pos_max_cm: 3.288226528441629
    pos_std_mm: 7.829474177988939
    ori_mean: 0.010482696206212783
    ori_max: 0.04759233351051135
    ori_std: 0.013271793230782945
    energy_thrusters: 295778.639636053
    energy_joints: 387.4960544325232
    pos_rate: 0.11873073469404023
    saturated_fraction_thrusters: 0.200075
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
  k3:
  - 0.02
  - 2.0
plant: space
scenario:
  name: space
  duration: 20.0
  transient: 5.0
overrides:
- controller=gsta
- plant=space
- scenario=space
reproduce: python -m benchmarks.run controller=gsta plant=space scenario=space '+controller.gain_sets.tuned={kp:3,kd:3,ks:0,k1:56.83,k2:28.3,k3:0.262}'
  controller.gain_set=tuned
study:
  name: space-gsta-space
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 2
  seed: 0
  identity: e9575a3e05306e61941c2a733746ae8b3fe37b84e12cb4f7f7dcb2a688d3f6c2
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: 78ff14a3619f4154959a6b241663619eb0c71c05
  dirty: false
  config_sha256: 8d68860e46b137ca7e468b46f4a2286d452c514f71ab43d6647e0e26611f2bd6
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
