# pendulum-lli on the SIMULATED rig: the rig backend (homing, encoders, limits, reset from rest)
# over the physics twin, in lockstep, so agents and tests exercise the rig's whole path without a Pi.
#   pendulum-lli --config config/lli-rig-sim.yaml
# For a real-time rehearsal: --set mode=real_time --set rig.simulated.pace_wall_clock=true
# Same keys as config/lli-rig.yaml (all optional); only what differs is listed here.
backend: rig
mode: lockstep

control:
  endpoint: tcp://127.0.0.1:10020
telemetry:
  endpoint: tcp://127.0.0.1:10021
lease:
  timeout_ms: 30000
soft_limit_m: 0.27

rig:
  hardware: simulated
  dt: 0.05
  amplitude: 7.1
  homing:
    max_wait_s: 300      # simulated time: the paper's pendulum takes a while to hang still
  reset:
    max_wait_s: 300
  simulated:
    model:               # docs/model.md names, as the twin's
      kind: full
    substep_s: 0.001     # physics sub-step: encoder edges are interpolated within it
    switch_position: 0.423
    end_stop: 0.44
    start: [0.1, 0.0, 0.0, 0.0]   # where the cart and pendulum are at "power-on"
    pace_wall_clock: false
    lockstep: true
    hand:                # a rehearsal of the free swing (pendulum-sysid run): once pendulum and cart
      angle: 0           # have been still at 0 V for rest_s, lift the pendulum to angle (rad), hold,
      rest_s: 3.0        # let go; times: how often. angle 0: no hand. E.g.
      lift_s: 1.0        #   --set rig.simulated.hand.angle=0.6
      hold_s: 1.0
      times: 1
