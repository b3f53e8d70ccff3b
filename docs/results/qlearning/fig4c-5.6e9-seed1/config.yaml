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
  limits: {xdot: 1.0, cos_theta: 1.0, sin_theta: 1.0, thetadot: 12.0}
  alpha: 0.1
  gamma: 0.95
  episodes: 8000000
  total_steps: 5600000000
  epsilon_min: 0.1
  epsilon_decay_fraction: 0.1
  bootstrap_terminal: true
  memory_limit_mb: 4096
  checkpoint_every_steps: 20000000
  log_every_episodes: 100
  save_best: false
