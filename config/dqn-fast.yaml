# pendulum-dqn, quick preset: the paper's task, γ and exploration, but a 128x128 network, one
# 256-sample gradient step after every environment step (instead of 1024-sample batches once per
# episode), a 3x higher learning rate and a target copy every 500 steps: about 1/16 of the
# paper's arithmetic per environment step, and the swing-up after 15-25k steps instead of 20-65k.
# Measured in agents/dqn/README.md. Same overrides as dqn-paper.yaml (--set seed=3, ...).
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
  net_arch: [128, 128]
  init: pytorch
  learning_rate: 1.0e-3
  gamma: 0.995
  buffer_size: 50000
  batch_size: 256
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
  total_timesteps: 60000
  threads: 0
  target_cache: true
  checkpoint_every_steps: 5000   # last.pb (the resumable state) at the first episode end after N more steps; also on Ctrl-C
