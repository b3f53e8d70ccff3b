# A validation grid for choosing among checkpoints, disjoint from the default (test) grid:
# factors 0.85/1.15, delays 7.5/17.5 ms, noise 5/12.5 mrad, starts 20..5 deg and -5..-20 deg, cart +-0.05 m.
factors: [0.85, 1.15]
action_delay_s: [0.0075, 0.0175]
measurement_noise_sigma_theta: [0.005, 0.0125]
theta0_deg: [[20, 5], [-5, -20]]
start_x: [-0.05, 0.05]
