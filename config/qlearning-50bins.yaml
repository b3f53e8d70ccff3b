# pendulum-qlearn, Fig. 4c/d of the paper: the 50-bin grid (50 edges on sin, cos, thetadot; 10 on
# x, xdot) on the full friction model (docs/model.md; the paper's §4). The Q-table has
# 3 x 11 x 11 x 51 x 51 x 51 = 48.2 M float32 entries (184 MB). Run:
#   pendulum-qlearn train --config config/qlearning-50bins.yaml --run-dir runs/qlearning-50bins
seed: 1
model:
  kind: full
  U: 12.0
task:
  episode_steps: 800
  x_max: 0.36
  reset_mode: experimental
env:
  endpoint: local
  action_noise_percent: 0
  timeout_ms: 5000
eval:
  every_steps: 10000000
  per_decade: 10
  theta0_deg: [10, -10]
  episodes: 10
qlearning:
  bins: {x: 10, xdot: 10, cos_theta: 50, sin_theta: 50, thetadot: 50}
  limits: {xdot: 1.0, cos_theta: 1.0, sin_theta: 1.0, thetadot: 12.0}   # x: task.x_max
  alpha: 0.1
  gamma: 0.95            # the paper's value for the fine grid
  # Planned episodes (epsilon schedule d = episodes / 10): 1e5 episodes are about 7e7 steps, some
  # 6 min of one core for the full model; the paper's 5.6e9 steps would take about 8 hours.
  episodes: 100000
  total_steps: 0         # a cap, checked at episode ends (0: none)
  epsilon_min: 0.1
  epsilon_decay_fraction: 0.1
  bootstrap_terminal: true
  memory_limit_mb: 4096
  checkpoint_every_steps: 50000000
  log_every_episodes: 100
  save_best: false           # each best table would be another 184 MB write
