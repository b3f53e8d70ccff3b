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
# Diagnostics: specialists trained on one mismatched plant (their "nominal" plant is that one).
train fast-omega08-fixed --config config/dqn-fast.yaml --set dqn.total_timesteps=100000 --set dqn.threads=1 \
  --set model.omega=3.905322456951239
train fast-noise175-fixed --config config/dqn-fast.yaml --set dqn.total_timesteps=150000 --set dqn.threads=1 \
  --set task.measurement_noise_sigma_theta=0.0175
train fast-noise175-hist4-fixed --config config/dqn-fast.yaml --set dqn.total_timesteps=150000 --set dqn.threads=1 \
  --set task.measurement_noise_sigma_theta=0.0175 --set dqn.observation_history=4
# The noise-trained history run's best.pb at step 75 000 (the finished run's best.pb is a later
# one): the same run stopped just after that evaluation (training is deterministic).
[ -f "$runs/fast-noise175-hist4-fixed-75k/best.pb" ] || nice -n 10 "$dqn" train --config config/dqn-fast.yaml \
  --run-dir "$runs/fast-noise175-hist4-fixed-75k" --set dqn.total_timesteps=150000 --set dqn.threads=1 \
  --set task.measurement_noise_sigma_theta=0.0175 --set dqn.observation_history=4 --stop-after-steps 75001
# Levers: omega drawn from a wider range than the test's, and the last 4 observations as input.
train fast-rand-omega35-300k --config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1 \
  --set 'model.randomize.omega=[0.65,1.35]'
train fast-rand-omega35-hist4-300k --config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 \
  --set dqn.threads=1 --set 'model.randomize.omega=[0.65,1.35]' --set dqn.observation_history=4
# The same with omega x[0.7, 1.3], trained in 20 000-step chunks (resume is exact: the run is the
# uninterrupted one) keeping last.pb of every chunk; the policy scored is the snapshot chosen on
# validation-grid.yaml (plants disjoint from the test grid), not the best on the nominal plant.
snapshots() {  # name, total, chunk, then the train arguments
  local name=$1 total=$2 chunk=$3; shift 3
  local d=$runs/$name step
  mkdir -p "$d.snap"
  if [ ! -f "$d/last.pb" ]; then nice -n 10 "$dqn" train --run-dir "$d" --stop-after-steps "$chunk" "$@" \
      --set dqn.total_timesteps="$total" > /dev/null; fi
  while :; do
    step=$(/usr/bin/python3 scripts/dqn_checkpoint.py "$d/last.pb" | sed -E 's/.*train step ([0-9]+).*/\1/')
    cp "$d/last.pb" "$d.snap/step$step.pb"
    [ -f "$d/summary.json" ] && break
    nice -n 10 "$dqn" train --resume "$d" --stop-after-steps $((step + chunk)) > /dev/null
  done
}
snapshots fast-rand-omega30-hist4-300k 300000 20000 --config config/dqn-randomized.yaml --set dqn.threads=1 \
  --set 'model.randomize.omega=[0.7,1.3]' --set dqn.observation_history=4
chosen=$(/usr/bin/python3 $out/select_snapshot.py --dqn "$dqn" --grid $out/validation-grid.yaml \
  $(ls "$runs"/fast-rand-omega30-hist4-300k.snap/step*.pb | sort -V) | tail -n 1)
cp "$chosen" "$runs/fast-rand-omega30-hist4-300k/chosen.pb"

snapshots fast-noise175-omega30-hist4 150000 15000 --config config/dqn-fast.yaml --set dqn.threads=1 \
  --set task.measurement_noise_sigma_theta=0.0175 --set dqn.observation_history=4 --set 'model.randomize.omega=[0.7,1.3]'
chosen=$(/usr/bin/python3 $out/select_snapshot.py --dqn "$dqn" --grid $out/validation-grid.yaml \
  --set task.measurement_noise_sigma_theta=0 $(ls "$runs"/fast-noise175-omega30-hist4.snap/step*.pb | sort -V) | tail -n 1)
cp "$chosen" "$runs/fast-noise175-omega30-hist4/chosen.pb"
mkdir -p "$out/fast-noise175-hist4-fixed-75k"
cp "$runs/fast-noise175-hist4-fixed-75k/best.pb" "$out/fast-noise175-hist4-fixed-75k/best.pb"

grid() {  # name, then robustness arguments (the runs trained with noise are scored on the clean plant)
  local n=$1; shift
  local ck="$runs/$n/best.pb"; [ -f "$runs/$n/chosen.pb" ] && ck="$runs/$n/chosen.pb"
  "$dqn" robustness --checkpoint "$ck" --out "$runs/$n/robustness" --label "$n" "$@" > /dev/null
  mkdir -p "$out/$n"
  cp "$runs/$n/config.yaml" "$runs/$n/robustness/robustness.csv" "$out/$n/"
  if [ -f "$runs/$n/summary.json" ]; then cp "$runs/$n/summary.json" "$out/$n/"; fi
  if [ -f "$runs/$n/selection/robustness.csv" ]; then cp "$runs/$n/selection/robustness.csv" "$out/$n/selection.csv"; fi
}
for n in fast-nominal fast-randomized fast-randomized-300k fast-randomized-300k-s2 fast-randomized30-300k paper-nominal \
    paper-randomized fast-omega08-fixed fast-rand-omega35-300k fast-rand-omega35-hist4-300k fast-rand-omega30-hist4-300k; do
  grid $n
done
for n in fast-noise175-fixed fast-noise175-hist4-fixed fast-noise175-hist4-fixed-75k fast-noise175-omega30-hist4; do
  grid $n --set task.measurement_noise_sigma_theta=0
done
# Third round (README.md): the paper preset with noise training and a history, and what was added
# to it; then the quick preset, randomised, with a history and random starts.
paper_noise=(--config config/dqn-paper.yaml --set dqn.threads=1 --set dqn.observation_history=4
  --set task.measurement_noise_sigma_theta=0.0175)
train paper-noise175-hist4 "${paper_noise[@]}"
train paper-noise175-hist4-s2 "${paper_noise[@]}" --set seed=2
train paper-noise175-hist4-omega20 "${paper_noise[@]}" --set 'model.randomize.omega=[0.8,1.2]'
train paper-noise175-hist4-randreset "${paper_noise[@]}" --set task.reset_mode=random_theta_thetadot
train paper-noise175-hist4-omega20-300k "${paper_noise[@]}" --set 'model.randomize.omega=[0.8,1.2]' \
  --set dqn.total_timesteps=300000
train paper-noise175-hist4-omega30-300k "${paper_noise[@]}" --set 'model.randomize.omega=[0.7,1.3]' \
  --set dqn.total_timesteps=300000
train paper-rand-noise175-hist4 --config config/dqn-paper.yaml --set dqn.threads=1 --set dqn.observation_history=4 \
  --set 'model.randomize.factor=[0.8,1.2]' --set 'model.randomize.action_delay_s=[0,0.02]' \
  --set 'model.randomize.measurement_noise_sigma_theta=[0.0175,0.0175]'
fast_rand=(--config config/dqn-randomized.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1
  --set dqn.observation_history=4 --set task.reset_mode=random_theta_thetadot)
train fast-rand-hist4-randreset "${fast_rand[@]}"
train fast-rand-noise175-hist4-randreset "${fast_rand[@]}" --set 'model.randomize.measurement_noise_sigma_theta=[0.0175,0.0175]'
for n in paper-noise175-hist4 paper-noise175-hist4-s2 paper-noise175-hist4-omega20 paper-noise175-hist4-omega20-300k \
    paper-noise175-hist4-omega30-300k paper-noise175-hist4-randreset; do
  grid $n --set task.measurement_noise_sigma_theta=0
done
for n in paper-rand-noise175-hist4 fast-rand-hist4-randreset fast-rand-noise175-hist4-randreset; do
  grid $n
done
cp "$runs/paper-noise175-hist4/best.pb" "$out/paper-noise175-hist4/best.pb"

# Fourth round (README.md): the last 16 observations as input (0.8 s), and best.pb chosen during
# training by its worst score on the validation plants (eval.selection = validation-grid.yaml).
sel="eval.selection={factors: [0.85, 1.15], action_delay_s: [0.0075, 0.0175], measurement_noise_sigma_theta: [0.005, 0.0125], theta0_deg: [[20, 5], [-5, -20]], start_x: [-0.05, 0.05]}"
omega20=(--config config/dqn-fast.yaml --set dqn.total_timesteps=300000 --set dqn.threads=1
  --set 'model.randomize.omega=[0.8,1.2]' --set dqn.observation_history=16)
rand16=(--config config/dqn-randomized.yaml --set dqn.threads=1 --set dqn.observation_history=16)
train fast-omega20-hist16 "${omega20[@]}"
train fast-omega20-hist16-s2 "${omega20[@]}" --set seed=2
train fast-omega30-hist16 "${omega20[@]}" --set 'model.randomize.omega=[0.7,1.3]'
train fast-rand-hist16 "${rand16[@]}" --set dqn.total_timesteps=300000
for s in 1 2 3 4; do train fast-omega20-hist16-sel$([ $s = 1 ] || echo -s$s) "${omega20[@]}" --set seed=$s --set "$sel"; done
train fast-rand-hist16-sel "${rand16[@]}" --set dqn.total_timesteps=300000 --set "$sel"
train fast-rand-hist16-sel-s2 "${rand16[@]}" --set dqn.total_timesteps=300000 --set seed=2 --set "$sel"
train fast-rand-hist16-sel-ddqn "${rand16[@]}" --set dqn.total_timesteps=300000 --set dqn.double_dqn=true --set "$sel"
train fast-rand-hist16-sel-600k "${rand16[@]}" --set dqn.total_timesteps=600000 --set "$sel"
train fast-rand-hist16-sel-600k-s2 "${rand16[@]}" --set dqn.total_timesteps=600000 --set seed=2 --set "$sel"
train fast-rand-omega25-hist16-sel-600k "${rand16[@]}" --set dqn.total_timesteps=600000 \
  --set 'model.randomize.omega=[0.75,1.25]' --set "$sel"
# The paper preset with history 16, stopped at 85 000 steps (it had not learned; not scored).
for n in paper-omega20-hist16 paper-noise175-omega20-hist16; do
  noise=(); [ $n = paper-omega20-hist16 ] || noise=(--set task.measurement_noise_sigma_theta=0.0175)
  [ -f "$runs/$n/last.pb" ] || nice -n 10 "$dqn" train --run-dir "$runs/$n" --config config/dqn-paper.yaml \
    --set dqn.threads=1 --set 'model.randomize.omega=[0.8,1.2]' --set dqn.observation_history=16 "${noise[@]}" \
    --stop-after-steps 85001
done
train fast-rand-hist16-sel-600k-eps05 "${rand16[@]}" --set dqn.total_timesteps=600000 \
  --set dqn.exploration_final_eps=0.05 --set dqn.exploration_fraction=0.5 --set "$sel"
train fast-rand-hist32-sel-600k "${rand16[@]}" --set dqn.observation_history=32 --set dqn.total_timesteps=600000 --set "$sel"
train fast-rand-hist32-sel-600k-s2 "${rand16[@]}" --set dqn.observation_history=32 --set dqn.total_timesteps=600000 \
  --set seed=2 --set "$sel"
train fast-rand-hist16-sel-net256 "${rand16[@]}" --set dqn.total_timesteps=300000 --set 'dqn.net_arch=[256,256]' --set "$sel"
for s in 2 3 4; do
  train fast-rand-hist16-sel-net256-s$s "${rand16[@]}" --set dqn.total_timesteps=300000 --set 'dqn.net_arch=[256,256]' \
    --set seed=$s --set "$sel"
done
for s in 1 2; do
  train fast-omega20-hist16-sel-net256$([ $s = 1 ] || echo -s$s) "${omega20[@]}" --set 'dqn.net_arch=[256,256]' --set seed=$s \
    --set "$sel"
done
# The 300 000-step run continued to 600 000 (constant epsilon: the same as a 600 000-step run).
if [ ! -f "$runs/fast-rand-hist16-sel-net256-600k/summary.json" ]; then
  [ -d "$runs/fast-rand-hist16-sel-net256-600k" ] || cp -r "$runs/fast-rand-hist16-sel-net256" "$runs/fast-rand-hist16-sel-net256-600k"
  nice -n 10 "$dqn" train --resume "$runs/fast-rand-hist16-sel-net256-600k" --set dqn.total_timesteps=600000
fi
# A margin: trained (and chosen) with the track ending at 0.30 m, scored on the 0.36 m track.
train fast-rand-hist16-sel-xmax30 "${rand16[@]}" --set dqn.total_timesteps=300000 --set task.x_max=0.30 --set "$sel"
train fast-omega20-hist16-sel-xmax30 "${omega20[@]}" --set task.x_max=0.30 --set "$sel"
for n in fast-omega20-hist16 fast-omega20-hist16-s2 fast-omega30-hist16 fast-rand-hist16 fast-omega20-hist16-sel \
    fast-omega20-hist16-sel-s2 fast-omega20-hist16-sel-s3 fast-omega20-hist16-sel-s4 fast-rand-hist16-sel \
    fast-rand-hist16-sel-s2 fast-rand-hist16-sel-ddqn fast-rand-hist16-sel-600k fast-rand-hist16-sel-600k-s2 \
    fast-rand-omega25-hist16-sel-600k fast-rand-hist16-sel-600k-eps05 fast-rand-hist32-sel-600k \
    fast-rand-hist32-sel-600k-s2 fast-rand-hist16-sel-net256 fast-rand-hist16-sel-net256-s2 \
    fast-rand-hist16-sel-net256-s3 fast-rand-hist16-sel-net256-s4 fast-rand-hist16-sel-net256-600k \
    fast-omega20-hist16-sel-net256 fast-omega20-hist16-sel-net256-s2; do
  grid $n --set task.measurement_noise_sigma_theta=0
done
for n in fast-rand-hist16-sel-xmax30 fast-omega20-hist16-sel-xmax30; do
  grid $n --set task.measurement_noise_sigma_theta=0 --set task.x_max=0.36
done
cp "$runs/fast-rand-hist16-sel-600k/best.pb" "$out/fast-rand-hist16-sel-600k/best.pb"
cp "$runs/fast-rand-hist16-sel-net256/best.pb" "$out/fast-rand-hist16-sel-net256/best.pb"

# Fifth round (README.md): each observation of the input with the action that led to it
# (dqn.observe_last_action), and a lower learning rate.
act16=("${rand16[@]}" --set dqn.observe_last_action=true)
train fast-rand-hist16-act-sel "${act16[@]}" --set dqn.total_timesteps=300000 --set "$sel"
for s in 2 3 4; do train fast-rand-hist16-act-sel-s$s "${act16[@]}" --set dqn.total_timesteps=300000 --set seed=$s --set "$sel"; done
train fast-omega20-hist16-act-sel "${omega20[@]}" --set dqn.observe_last_action=true --set "$sel"
for s in 1 2; do
  train fast-rand-hist16-act-sel-net256$([ $s = 1 ] || echo -s$s) "${act16[@]}" --set dqn.total_timesteps=300000 \
    --set 'dqn.net_arch=[256,256]' --set seed=$s --set "$sel"
  train fast-rand-hist16-act-sel-buf200k$([ $s = 1 ] || echo -s$s) "${act16[@]}" --set dqn.total_timesteps=300000 \
    --set dqn.buffer_size=200000 --set seed=$s --set "$sel"
done
train fast-rand-hist16-act-sel-polyak "${act16[@]}" --set dqn.total_timesteps=300000 --set dqn.tau=0.02 \
  --set dqn.target_update_interval=10 --set "$sel"
for s in 1 2 3 4; do
  train fast-rand-hist16-act-sel-lr3e4-600k$([ $s = 1 ] || echo -s$s) "${act16[@]}" --set dqn.total_timesteps=600000 \
    --set dqn.learning_rate=3e-4 --set seed=$s --set "$sel"
done
train fast-rand-omega75-hist16-act-sel-lr3e4-600k "${act16[@]}" --set dqn.total_timesteps=600000 \
  --set dqn.learning_rate=3e-4 --set 'model.randomize.omega=[0.75,1.2]' --set "$sel"
# Controls: the learning rate alone (no last action); and the 256x256 network at 3e-4, four seeds.
for s in 1 2; do
  train fast-rand-hist16-sel-lr3e4-600k$([ $s = 1 ] || echo -s$s) "${rand16[@]}" --set dqn.total_timesteps=600000 \
    --set dqn.learning_rate=3e-4 --set seed=$s --set "$sel"
done
for s in 1 2 3 4; do
  train fast-rand-hist16-act-sel-lr3e4-net256-600k$([ $s = 1 ] || echo -s$s) "${act16[@]}" --set dqn.total_timesteps=600000 \
    --set dqn.learning_rate=3e-4 --set 'dqn.net_arch=[256,256]' --set seed=$s --set "$sel"
done
# Seeds 1 and 2 of the 600 000-step runs continued to 1 200 000 (constant epsilon: the same as a
# 1 200 000-step run).
for s in 1 2; do
  sfx=$([ $s = 1 ] || echo -s$s)
  if [ ! -f "$runs/fast-rand-hist16-act-sel-lr3e4-1200k$sfx/summary.json" ] ||
     ! grep -q '"total_steps": 1200000' "$runs/fast-rand-hist16-act-sel-lr3e4-1200k$sfx/summary.json"; then
    [ -d "$runs/fast-rand-hist16-act-sel-lr3e4-1200k$sfx" ] ||
      cp -r "$runs/fast-rand-hist16-act-sel-lr3e4-600k$sfx" "$runs/fast-rand-hist16-act-sel-lr3e4-1200k$sfx"
    nice -n 10 "$dqn" train --resume "$runs/fast-rand-hist16-act-sel-lr3e4-1200k$sfx" --set dqn.total_timesteps=1200000
  fi
done
for n in fast-rand-hist16-act-sel fast-rand-hist16-act-sel-s2 fast-rand-hist16-act-sel-s3 fast-rand-hist16-act-sel-s4 \
    fast-omega20-hist16-act-sel fast-rand-hist16-act-sel-net256 fast-rand-hist16-act-sel-net256-s2 \
    fast-rand-hist16-act-sel-buf200k fast-rand-hist16-act-sel-buf200k-s2 fast-rand-hist16-act-sel-polyak \
    fast-rand-hist16-act-sel-lr3e4-600k fast-rand-hist16-act-sel-lr3e4-600k-s2 fast-rand-hist16-act-sel-lr3e4-600k-s3 \
    fast-rand-hist16-act-sel-lr3e4-600k-s4 fast-rand-omega75-hist16-act-sel-lr3e4-600k \
    fast-rand-hist16-act-sel-lr3e4-1200k fast-rand-hist16-act-sel-lr3e4-1200k-s2 fast-rand-hist16-sel-lr3e4-600k \
    fast-rand-hist16-sel-lr3e4-600k-s2 fast-rand-hist16-act-sel-lr3e4-net256-600k \
    fast-rand-hist16-act-sel-lr3e4-net256-600k-s2 fast-rand-hist16-act-sel-lr3e4-net256-600k-s3 \
    fast-rand-hist16-act-sel-lr3e4-net256-600k-s4; do
  grid $n --set task.measurement_noise_sigma_theta=0
done
for n in fast-rand-hist16-act-sel-lr3e4-600k fast-rand-hist16-act-sel-lr3e4-net256-600k \
    fast-rand-hist16-act-sel-lr3e4-net256-600k-s4; do
  cp "$runs/$n/best.pb" "$out/$n/best.pb"
done
# Seed 4 of the 256x256 run again, with best.pb chosen on validation-grid-rest.yaml (the same plants
# and a start from rest): the training is the same (a selection only adds evaluations).
selrest="eval.selection={factors: [0.85, 1.15], action_delay_s: [0.0075, 0.0175], measurement_noise_sigma_theta: [0.005, 0.0125], theta0_deg: [[20, 5], [-5, -20], [0, 0]], start_x: [-0.05, 0.05]}"
# Seeds 5 to 13 with that selection too (7 to 13 to measure how often the recipe meets the target).
for s in 4 5 6 7 8 9 10 11 12 13; do
  train fast-rand-hist16-act-selrest-lr3e4-net256-600k-s$s "${act16[@]}" --set dqn.total_timesteps=600000 \
    --set dqn.learning_rate=3e-4 --set 'dqn.net_arch=[256,256]' --set seed=$s --set "$selrest"
  grid fast-rand-hist16-act-selrest-lr3e4-net256-600k-s$s --set task.measurement_noise_sigma_theta=0
done
for s in 5 6 8 11; do  # seeds 6 and 11 meet the target alone; 8, 5 and 6 are choice B's ensemble
  cp "$runs/fast-rand-hist16-act-selrest-lr3e4-net256-600k-s$s/best.pb" "$out/fast-rand-hist16-act-selrest-lr3e4-net256-600k-s$s/"
done
# The seven seeds, and three choices among them fixed before seeds 7-10 were scored: the best
# best_selection_score, the ensemble of the three best by it, the ensemble of all seven.
/usr/bin/python3 "$out/recipe_seeds.py" --dqn "$dqn" --runs "$runs" --out "$out/recipe-seeds" \
  fast-rand-hist16-act-selrest-lr3e4-net256-600k-s{4,5,6,7,8,9,10}
# The replication: the same choices on three fresh seeds, and on all ten.
/usr/bin/python3 "$out/recipe_seeds.py" --dqn "$dqn" --runs "$runs" --out "$out/recipe-seeds-11-13" \
  fast-rand-hist16-act-selrest-lr3e4-net256-600k-s{11,12,13}
/usr/bin/python3 "$out/recipe_seeds.py" --dqn "$dqn" --runs "$runs" --out "$out/recipe-seeds-4-13" \
  fast-rand-hist16-act-selrest-lr3e4-net256-600k-s{4,5,6,7,8,9,10,11,12,13}
# Ensembles (the sum of the networks' Q-values) of 1-3 of the eight lr 3e-4 policies, ranked on
# validation-grid-rest.yaml.
/usr/bin/python3 "$out/ensembles.py" --dqn "$dqn" --runs "$runs" --out "$out/ensembles.csv" --max-size 3 \
  fast-rand-hist16-act-sel-lr3e4-600k{,-s2,-s3,-s4} fast-rand-hist16-act-sel-lr3e4-net256-600k{,-s2,-s3,-s4}

/usr/bin/python3 scripts/plot_robustness.py --run "nominal (100k)=$runs/fast-nominal/robustness" \
  --run "randomised (100k)=$runs/fast-randomized/robustness" \
  --run "randomised (300k)=$runs/fast-randomized-300k/robustness" \
  --run "randomised (300k, seed 2)=$runs/fast-randomized-300k-s2/robustness" \
  --run "randomised ±30 % (300k)=$runs/fast-randomized30-300k/robustness" \
  --run "nominal, paper preset=$runs/paper-nominal/robustness" \
  --run "randomised, paper preset=$runs/paper-randomized/robustness" \
  --run "randomised, ω ±35 % (300k)=$runs/fast-rand-omega35-300k/robustness" \
  --run "randomised, ω ±35 %, history 4 (300k)=$runs/fast-rand-omega35-hist4-300k/robustness" \
  --run "randomised, ω ±30 %, history 4, chosen on validation=$runs/fast-rand-omega30-hist4-300k/robustness" \
  --run "noise-trained (150k)=$runs/fast-noise175-fixed/robustness" \
  --run "noise-trained, history 4 (150k)=$runs/fast-noise175-hist4-fixed/robustness" \
  --run "noise-trained, history 4 (step 75k)=$runs/fast-noise175-hist4-fixed-75k/robustness" \
  --run "noise-trained, history 4, ω ±30 %, chosen on validation=$runs/fast-noise175-omega30-hist4/robustness" \
  --out "$out/robustness.png" --table "$out/robustness.md" --csv "$out/robustness.csv" --target 0.85
# The fourth round's best beside the nominal and earlier policies.
/usr/bin/python3 scripts/plot_robustness.py --run "nominal (quick preset)=$out/fast-nominal" \
  --run "nominal, paper preset=$out/paper-nominal" --run "randomised ±20 % (300k)=$out/fast-randomized-300k" \
  --run "paper preset, σθ 17.5 mrad, history 4=$out/paper-noise175-hist4" --run "ω ±20 %, history 16=$out/fast-omega20-hist16" \
  --run "randomised ±20 %, history 16, selection (600k)=$out/fast-rand-hist16-sel-600k" \
  --run "randomised ±20 %, history 16, selection, 256×256=$out/fast-rand-hist16-sel-net256" \
  --out "$out/fourth-round.png" --table "$out/fourth-round.md" --csv "$out/fourth-round.csv" --target 0.85
# The fifth round's best beside the nominal policy and the fourth round's best.
/usr/bin/python3 scripts/plot_robustness.py --run "nominal (quick preset)=$out/fast-nominal" \
  --run "randomised ±20 %, history 16, selection (600k; fourth round)=$out/fast-rand-hist16-sel-600k" \
  --run "+ last action, lr 3e-4 (600k)=$out/fast-rand-hist16-act-sel-lr3e4-600k" \
  --run "+ last action, lr 3e-4 (600k), seed 2=$out/fast-rand-hist16-act-sel-lr3e4-600k-s2" \
  --run "lr 3e-4 without the last action (600k)=$out/fast-rand-hist16-sel-lr3e4-600k" \
  --run "+ last action, lr 3e-4, 256×256 (600k)=$out/fast-rand-hist16-act-sel-lr3e4-net256-600k" \
  --run "+ last action, lr 3e-4, 256×256 (600k), seed 4=$out/fast-rand-hist16-act-sel-lr3e4-net256-600k-s4" \
  --out "$out/fifth-round.png" --table "$out/fifth-round.md" --csv "$out/fifth-round.csv" --target 0.85
