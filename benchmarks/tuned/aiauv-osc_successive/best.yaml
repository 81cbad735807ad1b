# best gains of osc_successive on aiauv (paper), benchmarks.tune; reproduce:
#   python -m benchmarks.run controller=osc_successive scenario=paper '+controller.gain_sets.tuned={kp:99.06,kd:57.69,ks:0}' controller.gain_set=tuned
controller: osc_successive
gain_sets:
  tuned:
    kp: 99.06
    kd: 57.69
    ks: 0.0
feasible: true
objective:
  value: 0.2912289896028428
  error: 0.2912289896028428
  definition: 'error = 0.5 * pos_mean_cm / ref + 0.5 * ori_mean / ref (steady state after 5 s); feasible:
    energy_<g> <= 1.2 x ref and saturated_fraction_<g> <= 1.5 x max(ref, 0.01) for g = thrusters, joints;
    infeasible: error + 10 * (1 + violation); diverged/failed: 100'
metrics:
  status: ok
  pos_mean_cm: 0.36770624168406124
  pos_max_cm: 0.39789402710544536
  pos_std_mm: 0.16969595064789775
  ori_mean: 0.013296788677828693
  ori_max: 0.013574251858591173
  ori_std: 0.00017562184780273578
  energy_thrusters: 8338.098034546381
  energy_joints: 665.7697343473961
  pos_rate: 0.0003011981468209539
  saturated_fraction_thrusters: 0.014285714285714285
  saturated_fraction_joints: 0.01093125
trial: 29
searched:
  kp: 99.06
  kd: 57.69
paper_gains:
  gain_set: paper
  gains:
    kp: 10.0
    kd: 6.3
    ks: 0.0
  objective: 2.647341021783536
  error: 2.647341021783536
  feasible: true
  metrics:
    status: ok
    pos_mean_cm: 3.6016805989799323
    pos_max_cm: 3.9542950573240274
    pos_std_mm: 1.9088833165015555
    ori_mean: 0.11553987993251363
    ori_max: 0.11751019880101515
    ori_std: 0.0011604051560582692
    energy_thrusters: 8164.4507256803445
    energy_joints: 716.4924336005164
    pos_rate: -7.356261377807884e-05
    saturated_fraction_thrusters: 0.009721428571428572
    saturated_fraction_joints: 0.00526875
reference:
  law: standard
  gain_set: paper
  gains:
    kp: 1.2
    kd: 200.0
    ks: 0.0
  metrics:
    status: ok
    pos_mean_cm: 1.7409988303846342
    pos_max_cm: 2.567415364500097
    pos_std_mm: 5.695679761285617
    ori_mean: 0.035815899902962064
    ori_max: 0.053631090699753255
    ori_std: 0.006646313056558519
    energy_thrusters: 10265.57714440588
    energy_joints: 953.168610359569
    pos_rate: 0.03606124747257183
    saturated_fraction_thrusters: 0.0102
    saturated_fraction_joints: 0.016975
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
plant: aiauv
scenario:
  name: paper
  duration: 20.0
  transient: 5.0
overrides:
- controller=osc_successive
- scenario=paper
reproduce: python -m benchmarks.run controller=osc_successive scenario=paper '+controller.gain_sets.tuned={kp:99.06,kd:57.69,ks:0}'
  controller.gain_set=tuned
study:
  name: aiauv-osc_successive-paper
  storage: study.journal
  trials:
    COMPLETE: 30
  n_trials: 30
  n_jobs: 1
  seed: 0
  identity: 6ebe588c6bfe9804d46acfd399d6c45c205c7f55748f55caa70e0e2cc1ed9314
  sampler: TPESampler(multivariate=True, n_startup_trials=10, constant_liar=True), seeded per proposal
    with (seed, complete trials, worker)
  optuna: 5.1.0
provenance:
  commit: fc87c3000ce2c2d07ebae80ef26e4854ebe10b99
  dirty: false
  config_sha256: 9dbfc1a3131e6b90876cbbc337434752ab4963dd972b316c5baabf9d54c3e1f2
  versions:
    vmsctl: 0.1.0
    mujoco: 4.1.0
    numpy: 2.4.6
    scipy: 1.17.1
    python: 3.11.7
    hydra: 1.3.8
    omegaconf: 2.3.1
