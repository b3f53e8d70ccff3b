# Fig. 6 (seeds): ten seeds at 12 V, the spread of the best score between runs.
name: seeds
title: "Fig. 6: seeds 0-9 at 12 V (DQN)"
figure: "6"
agent: dqn
config: config/dqn-paper.yaml
parameter: seed
label: "seed"
values: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
steps: 150000
paper: {study: seeds}
expected: "every seed 0.93-0.94"
