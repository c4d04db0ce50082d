#!/usr/bin/env bash
# The committed MAPPO runs on areostationary_phasing_v1: from scratch (training/hyperparams/
# mappo.yml) and residual on passivity (results/rl/mappo/residual.yml), 3 seeds each, each
# seed trained then evaluated on the reference run's episode (seed 0, 1 episode). Two
# streams at a time (bash results/rl/mappo/run.sh scratch & bash results/rl/mappo/run.sh
# residual); STEPS agent-steps per seed (default 600000).
set -euo pipefail
kind=${1:?scratch or residual}
steps=${STEPS:-600000}
root=results/rl/mappo
env=areostationary_phasing_v1
for seed in 0 1 2; do
  run=$root/train/mappo-$kind-seed$seed
  if [ "$kind" = residual ]; then hp=(--hyperparams $root/residual.yml); else hp=(); fi
  nice -n 5 python -m training.train --env $env --algo mappo "${hp[@]}" --timesteps "$steps" \
    --seed "$seed" --out "$run" --eval-freq 0 --checkpoint-freq 200000 --progress-interval 120
  if [ "$kind" = residual ]; then
    nice -n 5 python $root/evaluate_residual.py --env $env --model "$run/model.zip" \
      --episodes 1 --seed 0 --out $root/eval/mappo-$kind-seed$seed
  else
    nice -n 5 sc-baselines evaluate --env $env --policy "sb3:$run/model.zip" --episodes 1 \
      --seed 0 --out $root/eval/mappo-$kind-seed$seed
  fi
done
