# Fig. 7a: the cart's dry (Coulomb) friction f_c, 0, 0.1, 1 and 10 times the identified value.
# At x10 (11.7 m/s^2) the friction nearly equals the motor's push at 12 V (12.7 m/s^2).
name: static_friction
title: "Fig. 7a: static friction f_c (DQN)"
figure: "7a"
agent: dqn
config: config/dqn-paper.yaml
parameter: model.f_c
label: "f_c [m/s²]"
values: [0.0, 0.1166390864012042, 1.166390864012042, 11.66390864012042]
seeds: [1]
steps: 150000
paper: {study: static-friction}
expected: "x10 fails (< 0.2); 0, x0.1 and x1 reach about 0.94"
