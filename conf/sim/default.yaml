# 1 ms RK4 steps (the paper: MATLAB ode4); the controller runs at every RK4 stage, like the
# paper's continuous controller.
defaults:
  - schema_sim
  - _self_

timestep: 0.001  # s
integrator: RK4
control: callback
control_rate: 1000.0  # Hz (sampled mode only)
record_every: 10  # steps between saved time-series rows
max_error: 10.0  # m or rad: a task error beyond this counts as divergence
progress_every: 2.0  # simulated s between progress lines on stderr (0: never)
video_fps: 0  # frames/s of qpos saved for playback (frames.npz; benchmarks.render); 0: off
