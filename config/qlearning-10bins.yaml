# pendulum-qlearn, Fig. 4a/b of the paper: the 10-bin grid on the idealised basic model at 8.47 V
# (docs/model.md; the paper's §4). Run:
#   pendulum-qlearn train --config config/qlearning-10bins.yaml --run-dir runs/qlearning-10bins
seed: 1
model:
  kind: basic            # no friction, one semi-implicit Euler step per dt
  U: 8.47
task:
  episode_steps: 800
  x_max: 0.36
  reset_mode: experimental
env:
  endpoint: local        # or tcp://host:port (pendulum-lli); --env overrides
  action_noise_percent: 0
  timeout_ms: 5000
eval:
  # The paper evaluated every 5000 steps; at 1e9+ steps that would cost more than the training,
  # so: every 1e7 steps plus 10 points per decade for the log-scale plot.
  every_steps: 10000000
  per_decade: 10
  theta0_deg: [10, -10]
  episodes: 10
qlearning:
  bins: {x: 10, xdot: 10, cos_theta: 10, sin_theta: 10, thetadot: 10}   # n edges, n+1 cells
  limits: {xdot: 1.0, cos_theta: 1.0, sin_theta: 1.0, thetadot: 12.0}   # x: task.x_max
  alpha: 0.1
  gamma: 0.99
  # Planned episodes: they set the epsilon schedule (d = episodes / 10) and so the run's length.
  # 2e5 episodes are 8.4e7 steps (about 5 s); 2e6 are 6.9e8, 1.3e7 are 4.2e9 (docs/results/qlearning).
  episodes: 200000
  total_steps: 0         # a cap, checked at episode ends (0: none)
  epsilon_min: 0.1
  epsilon_decay_fraction: 0.1
  bootstrap_terminal: true   # as the authors' code: terminal transitions bootstrap too
  memory_limit_mb: 4096
  checkpoint_every_steps: 100000000
  log_every_episodes: 100    # learning.csv rows are means over blocks of 100 episodes
  save_best: true
