# Fig. 4: tabular Q-learning on the 10-bin grid (idealised model, Fig. 4a/b) and the 50-bin grid
# (Fig. 4c/d). The paper needed 1e7-1e10 steps; the budget below is what a 2-core machine does in
# about an hour per grid, so expect the early part of the paper's curves, not their end.
name: qlearning_grids
title: "Fig. 4: tabular Q-learning grids"
figure: "4"
agent: qlearn
config: config/qlearning.yaml
parameter: qlearning.bins
label: "grid (sin θ, cos θ, θ̇, x, ẋ)"
values:
  - label: "10 bins"
    set: {model.kind: basic, qlearning.bins: [10, 10, 10, 10, 10], qlearning.gamma: 0.99}
  - label: "50 bins"
    set: {qlearning.bins: [50, 50, 50, 10, 10], qlearning.gamma: 0.95}
seeds: [1]
steps: 100000000
paper:
  source: "paper text (no published data): 10 bins 0.55 at most by 1e10 steps; 50 bins about 0.8 after 5.6e9 steps"
  scores: {"10 bins": 0.55, "50 bins": 0.8}
expected: "10 bins: above 0 only after about 1e7 steps; 50 bins: above 0 only after about 1e8 steps"
