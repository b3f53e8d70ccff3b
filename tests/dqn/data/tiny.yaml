# A small, fast pendulum-dqn configuration for the tests (same schema as config/dqn-*.yaml).
seed: 3
model:
  kind: full
  U: 12.0
task:
  episode_steps: 200
env:
  endpoint: local
  action_noise_percent: 1.0     # exercises the per-episode noise streams on resume
  timeout_ms: 5000
eval:
  every_steps: 1000
  theta0_deg: [10, -10]
  episodes: 2
dqn:
  net_arch: [32, 32]
  batch_size: 64
  buffer_size: 2000             # smaller than the run: the ring wraps
  train_freq: [1, episode]
  gradient_steps: -1
  target_update_interval: 500
  total_timesteps: 3000
  threads: 1
  checkpoint_every_steps: 1000
