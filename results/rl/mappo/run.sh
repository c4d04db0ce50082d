#!/usr/bin/env bash
# The committed MAPPO runs on areostationary_phasing_v1 (results/rl/mappo/README.md): the zero
# and passivity references, then from scratch (training/hyperparams/mappo.yml) and residual on
# passivity (results/rl/mappo/residual.yml), 3 training seeds each, all six side by side; each
# trained for STEPS agent-steps (default 409600, 40 updates) and evaluated on the reference
# run's episode (seed 0, 1 episode).
#   bash results/rl/mappo/run.sh              # everything
#   bash results/rl/mappo/run.sh seed KIND S  # one training seed (KIND scratch or residual)
set -euo pipefail
root=results/rl/mappo
env=areostationary_phasing_v1
steps=${STEPS:-409600}

one_seed() {
  local kind=$1 seed=$2 run=$root/train/mappo-$1-seed$2 hp=()
  if [ "$kind" = residual ]; then hp=(--hyperparams $root/residual.yml); fi
  nice -n 5 python -m training.train --env $env --algo mappo "${hp[@]}" --timesteps "$steps" \
    --seed "$seed" --out "$run" --eval-freq 0 --checkpoint-freq 200000 --progress-interval 120
  if [ "$kind" = residual ]; then
    nice -n 5 python $root/evaluate_residual.py --env $env --model "$run/model.zip" \
      --episodes 1 --seed 0 --out $root/eval/mappo-$kind-seed$seed
  else
    nice -n 5 sc-baselines evaluate --env $env --policy "sb3:$run/model.zip" --episodes 1 \
      --seed 0 --out $root/eval/mappo-$kind-seed$seed
  fi
}

if [ "${1:-}" = seed ]; then one_seed "$2" "$3"; exit; fi
for policy in passivity zero; do
  nice -n 5 sc-baselines evaluate --env $env --policy $policy --episodes 1 --seed 0 \
    --out $root/eval/$policy
done
for kind in scratch residual; do
  for seed in 0 1 2; do one_seed $kind $seed & done
done
wait
