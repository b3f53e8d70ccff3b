# Fig. 4: tabular Q-learning on the 10-bin grid (idealised model at 8.47 V, Fig. 4a/b) and on the
# 50-bin grid (full model, Fig. 4c/d), each with its own agent config. The paper needed 1e7 to
# 1e10 steps; the budget below is about what a 2-core machine does in an hour or two per grid,
# so expect the beginning of the paper's curves, not their end.
name: qlearning_grids
title: "Fig. 4: tabular Q-learning grids"
figure: "4"
agent: qlearn
config: config/qlearning-10bins.yaml
parameter: qlearning.bins
label: "grid"
values:
  - label: "10 bins"
    config: config/qlearning-10bins.yaml
  - label: "50 bins"
    config: config/qlearning-50bins.yaml
seeds: [1]
steps: 100000000
paper:
  source: "paper text, no published data: 10 bins 0.55 at most by 1e10 steps, 50 bins about 0.8 after 5.6e9 steps"
  scores: {"10 bins": 0.55, "50 bins": 0.8}
expected: "10 bins: above 0 only after about 1e7 steps; 50 bins: above 0 only after about 1e8 steps"
