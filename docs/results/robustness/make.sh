#!/usr/bin/env bash
# The robustness report of this folder, from scratch: the training runs, the grid for each policy,
# the combined table and figure. Run from the clone's top folder after ./scripts/bootstrap.sh;
# every training resumes if interrupted (rerun this script). Wall times in README.md.
set -euo pipefail
runs=${RUNS:-runs/robust}
out=docs/results/robustness
dqn=${PENDULUM_BUILD_DIR:-build}/bin/pendulum-dqn
mkdir -p "$runs"
train() {  # name, then the train arguments
  local name=$1; shift
  if [ -f "$runs/$name/summary.json" ]; then return; fi
  if [ -f "$runs/$name/last.pb" ]; then nice -n 10 "$dqn" train --resume "$runs/$name"
  else nice -n 10 "$dqn" train --run-dir "$runs/$name" "$@"; fi
}
train fast-nominal --config config/dqn-fast.yaml --set dqn.total_timesteps=100000
train fast-randomized --config config/dqn-randomized.yaml
train fast-randomized-300k --config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1
train fast-randomized-300k-s2 --config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1 --set seed=2
train fast-randomized30-300k --config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1 \
  --set 'model.randomize.factor=[0.7,1.3]'
train paper-nominal --config config/dqn-paper.yaml
train paper-randomized --config config/dqn-paper.yaml --set dqn.threads=1 --set 'model.randomize.factor=[0.8,1.2]' \
  --set 'model.randomize.action_delay_s=[0,0.02]' --set 'model.randomize.measurement_noise_sigma_theta=[0,0.0175]'

names=(fast-nominal fast-randomized fast-randomized-300k fast-randomized-300k-s2 fast-randomized30-300k paper-nominal paper-randomized)
for n in "${names[@]}"; do
  "$dqn" robustness --checkpoint "$runs/$n/best.pb" --out "$runs/$n/robustness" --label "$n" > /dev/null
  mkdir -p "$out/$n"
  cp "$runs/$n/summary.json" "$runs/$n/config.yaml" "$runs/$n/robustness/robustness.csv" "$out/$n/"
done
/usr/bin/python3 scripts/plot_robustness.py --run "nominal (100k)=$runs/fast-nominal/robustness" \
  --run "randomised (100k)=$runs/fast-randomized/robustness" \
  --run "randomised (300k)=$runs/fast-randomized-300k/robustness" \
  --run "randomised (300k, seed 2)=$runs/fast-randomized-300k-s2/robustness" \
  --run "randomised ±30 % (300k)=$runs/fast-randomized30-300k/robustness" \
  --run "nominal, paper preset=$runs/paper-nominal/robustness" \
  --run "randomised, paper preset=$runs/paper-randomized/robustness" \
  --out "$out/robustness.png" --table "$out/robustness.md" --csv "$out/robustness.csv" --target 0.85
