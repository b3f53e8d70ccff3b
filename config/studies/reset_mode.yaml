# Fig. 6 (reset mode): training episodes start at rest hanging ("experimental", as on the rig) or
# from a random state; evaluation is the same protocol for both.
name: reset_mode
title: "Fig. 6: training reset mode (DQN)"
figure: "6"
agent: dqn
config: config/dqn-paper.yaml
parameter: task.reset_mode
label: "reset mode"
values: [experimental, random]
seeds: [1]
steps: 150000
paper: {study: experimental-vs-random}
expected: "experimental 0.93, random 0.92"
