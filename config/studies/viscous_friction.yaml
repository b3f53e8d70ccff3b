# Fig. 7b: the pendulum's viscous friction k_nu, 0, 0.1, 1 and 10 times the identified value.
name: viscous_friction
title: "Fig. 7b: pendulum viscous friction k_nu (DQN)"
figure: "7b"
agent: dqn
config: config/dqn-paper.yaml
parameter: model.k_nu
label: "k_ν [1/s]"
values: [0.0, 0.007035332644615993, 0.07035332644615992, 0.7035332644615993]
seeds: [1]
steps: 150000
paper: {study: dynamic-friction}
expected: "x10 degrades clearly (paper 0.40); the others about 0.94"
