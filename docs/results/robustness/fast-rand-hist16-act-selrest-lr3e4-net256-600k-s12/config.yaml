seed: 12
model:
  kind: full
  U: 12.0
  randomize:
    factor: [0.8, 1.2]
    action_delay_s: [0.0, 0.02]
    measurement_noise_sigma_theta: [0.0, 0.0175]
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
  selection: {factors: [0.85, 1.15], action_delay_s: [0.0075, 0.0175], measurement_noise_sigma_theta: [0.005, 0.0125], theta0_deg: [[20, 5], [-5, -20], [0, 0]], start_x: [-0.05, 0.05]}
dqn:
  net_arch: [256, 256]
  init: pytorch
  learning_rate: 3e-4
  gamma: 0.995
  buffer_size: 50000
  batch_size: 256
  learning_starts: 1000
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 500
  tau: 1.0
  exploration_initial_eps: 0.17787752200089602
  exploration_final_eps: 0.17787752200089602
  max_grad_norm: 10
  double_dqn: false
  time_limit_as_terminal: true
  total_timesteps: 600000
  threads: 1
  target_cache: true
  observation_history: 16
  observe_last_action: true
