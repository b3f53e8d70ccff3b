# pendulum-baseline: energy-based swing-up + discrete LQR about theta = pi (agents/baseline).
# Same layout as the RL agents' files; `baseline:` tunes the controller. The LQR gains are
# computed at start-up from q and r and the linearised model, never written here.
seed: 1
model:
  kind: full
  U: 12.0
task:
  episode_steps: 800
env:
  endpoint: local
  action_noise_percent: 0
  timeout_ms: 5000
eval:
  every_steps: 5000
  theta0_deg: [10, -10]
  episodes: 10
# `baseline:` was tuned by a random search (250 settings) scored by the mean protocol score over
# U = 5.9, 7.1, 8.2, 9.4 and 12 V (one set of settings for every voltage).
baseline:
  q: [20, 1, 100, 0.1]   # LQR weights on (x, xdot, theta - pi, thetadot)
  r: 0.003               # LQR weight on V^2 [1/V^2]
  lookahead: 3           # balance: search 3 steps of the three voltages, P as the end cost
  swing_gain: 100        # V per unit sin(theta): the energy pump's cart-velocity command
  energy_band: 0.1       # the pump fades out within this fraction of the upright energy
  centre_x: 320          # V/m: keeps the cart near the middle while swinging
  centre_xdot: 4         # V/(m/s)
  kick_energy: 0.001     # below this fraction of the upright energy, push to start swinging
  catch_angle: 0.6       # rad from upright where the LQR takes over ...
  catch_rate: 2          # ... if |thetadot| is below this [rad/s]
  release_angle: 0.8     # rad from upright beyond which the swing-up takes over again
