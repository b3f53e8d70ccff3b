# The model-based baseline (energy swing-up + LQR) over the voltage study's values, scored by the
# same protocol: the classical-control row beside the RL rows. Nothing is trained, so no budget.
name: baseline_voltage
title: "Baseline (energy swing-up + LQR) against U"
figure: "6a"
agent: baseline
subcommand: eval
config: config/baseline.yaml
parameter: model.U
label: "U [V]"
values: [2.4, 3.5, 4.7, 5.9, 7.1, 8.2, 9.4, 12.0]
seeds: [1]
paper: {study: tension-perf}
notes: "The paper column is the authors' DQN: this table puts classical control beside it."
