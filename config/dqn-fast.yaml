# pendulum-dqn, quick preset: the paper's task, network and exploration, but small batches and
# frequent updates ("every k steps, g gradient steps") instead of 1024-sample batches once per
# episode: about 1/8 of the paper's arithmetic per environment step. Measured in
# agents/dqn/README.md. Same overrides as dqn-paper.yaml (--set seed=3, --set model.U=7.1, ...).
seed: 1
model:
  kind: full
  U: 12.0
task:
  episode_steps: 800
  x_max: 0.36
  out_of_track_penalty: -400
  reset_mode: experimental
env:
  endpoint: local
  action_noise_percent: 0
  timeout_ms: 5000
eval:
  every_steps: 5000
  theta0_deg: [10, -10]
  episodes: 10
  target_score: 0.90
  stop_at_target: false
dqn:
  net_arch: [256, 256]
  init: pytorch
  learning_rate: 1.0e-3
  gamma: 0.995
  buffer_size: 50000
  batch_size: 128
  learning_starts: 1000
  train_freq: 1                  # every env step ...
  gradient_steps: 1              # ... one gradient step
  target_update_interval: 500
  tau: 1.0
  exploration_initial_eps: 0.17787752200089602
  exploration_final_eps: 0.17787752200089602
  max_grad_norm: 10
  double_dqn: false
  time_limit_as_terminal: true
  total_timesteps: 100000
  threads: 0
  target_cache: true
