# validation-grid.yaml and a start from rest (theta0 = 0: the daemon's reset and the rig's), where a
# policy whose greedy action at rest is 0 V never starts; disjoint from the default (test) grid,
# which starts at +-10 degrees and beyond. For eval.selection and for ranking ensembles.
factors: [0.85, 1.15]
action_delay_s: [0.0075, 0.0175]
measurement_noise_sigma_theta: [0.005, 0.0125]
theta0_deg: [[20, 5], [-5, -20], [0, 0]]
start_x: [-0.05, 0.05]
