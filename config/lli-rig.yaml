# pendulum-lli on the Raspberry Pi rig (the paper's §6), in REAL TIME. Installed as
# /etc/pendulum/lli-rig.yaml by scripts/systemd/install.sh; run by hand with
#   pendulum-lli --config config/lli-rig.yaml
# Every key is optional (these are the defaults unless noted); unknown keys are refused.
# Wiring, overlay and first homing: README "Running on the Raspberry Pi".
backend: rig
mode: real_time          # the real rig cannot run lockstep

control:
  endpoint: tcp://127.0.0.1:10010   # loopback; bind the Pi's LAN address to train from a PC
telemetry:
  endpoint: tcp://127.0.0.1:10011
lease:
  timeout_ms: 1000       # a silent controller loses the lease (and the motor goes to 0 V)
watchdog:
  ticks: 2               # 0 V after 2 ticks (100 ms) without a fresh command
# Daemon soft limit, inside the rig's own (rig.soft_margin): outward commands zeroed beyond it.
soft_limit_m: 0.27
log:
  level: info
  stats_interval_s: 60
realtime:
  priority: 50           # SCHED_FIFO for the control thread, libzmq's I/O thread one below (the unit allows it)
  lock_memory: true

rig:
  hardware: gpio         # gpio | simulated
  dt: 0.05               # s: one read/write per agent step (the paper's dt)
  amplitude: 7.1         # V: U of the actions (the paper's rig experiment)
  pins:                  # BCM numbers on `chip`
    chip: gpiochip0      # Pi 4: gpiochip0 (Pi 5 on older kernels: gpiochip4)
    enable: 23           # motor-driver enable: HIGH = run; put a pull-down on it
    direction: 16
    left_switch: 17
    right_switch: 18
    cart_a: 20
    cart_b: 21
    pendulum_a: 19
    pendulum_b: 26
    switch_active_low: true   # a pressed switch pulls the line to ground
    switch_bias: pull-up      # as-is | disabled | pull-up | pull-down
    encoder_bias: pull-up
  pwm:                   # kernel hardware PWM: dtoverlay=pwm,pin=12,func=4 -> pwmchip0/pwm0 on GPIO 12
    sysfs_root: /sys/class/pwm
    chip: 0
    channel: 0
    frequency_hz: 20000
    export_wait_ms: 2000
  encoders:
    metres_per_count: 3.990566037735849e-05   # 0.846 m / 21200 counts (pendule_pi)
    pendulum_counts_per_rev: 2400              # 600 lines x4
    cart_direction: 1                          # -1 if x grows leftwards (homing tells you)
    pendulum_direction: 1
    holdback_us: 200
  encoder_priority: 60   # SCHED_FIFO of the edge-decoding threads: above the control thread
  motor:
    supply_voltage: 12.0      # V at 100 % duty: U = PWM/255 * 12 V
    pwm_range: 255
    deadzone_negative: 13     # PWM counts added to non-zero commands (pendule_pi "low")
    deadzone_positive: 17     # (pendule_pi "high")
    max_voltage: 12.0
  filter:
    enabled: false            # at dt = 50 ms the cut-off would have to be < 10 Hz
    cutoff_hz: 12.5           # the original: 12.5 Hz at a 20 ms loop (set dt: 0.02 to match)
    publish_filtered: true
  hard_margin: 0.05      # m before a switch: latched FAULT (and the switches themselves)
  soft_margin: 0.10      # m inside the hard limit: outward commands zeroed
  fault_on_encoder_error: false   # lost edges are counted and logged; true: FAULT
  motor_timeout_s: 0.25  # no write() while driving for this long: FAULT (0: off)
  homing:
    on_activate: true    # false: no homing, x = 0 and theta = 0 where the rig is (bench only)
    fast_voltage: 3.0
    slow_voltage: 1.6
    backoff: 0.02
    seek_timeout_s: 30
    centre_gain: 40
    centre_min_voltage: 1.5
    centre_max_voltage: 3.0
    centre_tolerance: 0.003
    still_counts: 2      # the pendulum is "still" if its count spreads <= 2 for hold_s
    hold_s: 1.0
    max_wait_s: 180      # refuse homing if it still swings after this
    expected_half_length: 0.423   # m, middle to a switch
    length_tolerance: 0.03
  reset:                 # between episodes: back to x ~ 0, then wait until at rest
    centre_gain: 40
    centre_min_voltage: 1.5
    centre_max_voltage: 3.0
    x_tolerance: 0.01
    theta_tolerance: 0.05
    thetadot_tolerance: 0.1
    hold_s: 1.0
    max_wait_s: 180      # then "ready" anyway, with a warning in the log
  legacy:                # the original pendule_pi ASCII ports, for the authors' scripts (real time;
                         # a legacy client is one more controller: lease, watchdog)
    enabled: false
    host: 127.0.0.1      # the original bound every interface ("*"), without authentication
    state_port: 10001    # PUB "t x theta xdot thetadot"
    command_port: 10002  # SUB: an integer PWM in +-255
    max_idle_s: 1.0      # the daemon's watchdog stops a silent legacy client sooner (watchdog.ticks)
