# pendulum-lli serving the simulated twin in LOCKSTEP: each StepRequest advances exactly one dt,
# as fast as the client asks (how agents train over the network). Run:
#   pendulum-lli --config config/lli-sim.yaml
# Every key is optional (these are the defaults unless noted); unknown keys are refused.
backend: twin            # twin | rig (the rig needs a build with libgpiod; see config/lli-rig.yaml)
mode: lockstep           # lockstep (twin, or the rig on simulated hardware) | real_time

control:
  endpoint: tcp://127.0.0.1:10010   # ROUTER; loopback only unless you bind another address
  max_request_bytes: 4096           # larger requests get ERROR_CODE_OVERSIZED
  heartbeat_ms: 1000                # ZMTP heartbeats: a silent client is dropped after 3x this
telemetry:
  endpoint: tcp://127.0.0.1:10011   # PUB: one Observation per step / tick, to any observers
  lockstep: true                    # also publish in lockstep
lease:
  timeout_ms: 30000       # default 5000; generous here: an agent may train for seconds between episodes
watchdog:
  ticks: 2                # real time only: 0 V after this many ticks without a fresh command
  max_pending_steps: 16
# Beyond |x| > soft_limit_m commands pushing outward are zeroed. The twin has no track ends; at
# 0.4 m this never acts inside an episode (task.x_max = 0.36 m ends it first), so lockstep
# episodes equal the in-process twin's.
soft_limit_m: 0.4
log:
  level: info             # trace | debug | info | warn | error | critical | off
  stats_interval_s: 10    # periodic statistics (0: off)
security:
  curve: false            # true: CURVE encryption + authentication on both sockets (ZAP allow-lists)
  # server_key_file: keys/server.key          # pendulum-lli keygen keys/server (relative to this file)
  # controller_keys_file: keys/controllers.txt  # "<Z85 public key> name" per line: may take the lease
  # observer_keys_file: keys/observers.txt      # may only observe (Reset/Step: PERMISSION_DENIED)
  allow_insecure_network: false  # plain TCP on a non-loopback address is refused unless true
realtime:
  priority: 0             # SCHED_FIFO priority (0: normal scheduling)
  lock_memory: false

twin:
  model:                  # docs/model.md names, as the agents' `model:` section
    kind: full            # full | basic
    U: 12.0
  action_noise_percent: 0.0
  seed: 1                 # action noise; clients may reseed it with ResetRequest.noise_seed
  action_delay_s: 0.0     # a written voltage reaches the plant this much later
  measurement:            # report what the rig's encoders would (all 0: the exact state, the default)
    pendulum_counts_per_rev: 0   # theta quantised to 2 pi / this (the rig: 2400)
    metres_per_count: 0          # x quantised to this (the rig: 3.990566037735849e-05)
    sigma_theta: 0.0             # rad, Gaussian noise on theta before quantisation (x: 6e-3 x this)
