# Fig. 6a: the action amplitude U. Below ~5 V the cart cannot pump enough energy in one swing
# and the policy has to learn a multi-swing strategy; the paper shows a threshold around 4.7 V.
name: voltage
title: "Fig. 6a: action amplitude U (DQN)"
figure: "6a"
agent: dqn
config: config/dqn-paper.yaml
parameter: model.U
label: "U [V]"
values: [2.4, 3.5, 4.7, 5.9, 7.1, 8.2, 9.4, 12.0]
seeds: [1]
steps: 150000
paper: {study: tension-perf}
expected: "<= 0.15 at 2.4 V, rising through 4.7 V, >= 0.8 from 5.9 V on, >= 0.9 at 12 V"
