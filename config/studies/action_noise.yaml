# Fig. 7d: multiplicative noise on the cart force, F += N(0, sigma/100 |F|), sigma in %.
name: action_noise
title: "Fig. 7d: action noise (DQN)"
figure: "7d"
agent: dqn
config: config/dqn-paper.yaml
parameter: env.action_noise_percent
label: "action noise [%]"
values: [0, 0.1, 1, 10]
seeds: [1]
steps: 150000
paper: {study: action-noise}
expected: "harmless up to 10 % (about 0.93 each)"
