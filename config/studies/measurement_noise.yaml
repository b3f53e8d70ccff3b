# Fig. 7c: Gaussian noise on the observation (docs/task.md); sigma_theta in rad, shown in mrad.
# The rig's encoder has one count = 2.6 mrad.
name: measurement_noise
title: "Fig. 7c: measurement noise sigma_theta (DQN)"
figure: "7c"
agent: dqn
config: config/dqn-paper.yaml
parameter: task.measurement_noise_sigma_theta
label: "σθ [mrad]"
display_scale: 1000
values: [0.0, 0.00017453292519943296, 0.0008726646259971648, 0.0017453292519943296,
         0.002617993877991494, 0.008726646259971648, 0.017453292519943295,
         0.08726646259971647, 0.17453292519943295]
seeds: [1]
steps: 150000
paper: {study: encoder-noise}
expected: "<= 8.7 mrad keeps >= 0.85, 17.5 mrad degrades, >= 87 mrad fails"
