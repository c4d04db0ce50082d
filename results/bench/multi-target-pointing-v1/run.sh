#!/usr/bin/env bash
# The reference policies on sc_envs/MultiTargetPointing-v1 and, for comparison at the same
# commit, on v0, on the seeds and episode counts of the reference run
# results/bench/20261213T015848Z (its MultiTargetPointing-v0 entries): one episode, seed 0,
# on the default task and on the J~ (3.33) mismatch. Run from the repo root:
#   bash results/bench/multi-target-pointing-v1/run.sh
set -euo pipefail
out=results/bench/multi-target-pointing-v1
for version in v1 v0; do
  env="sc_envs/MultiTargetPointing-$version"
  for policy in scp-lqr scp-openloop eigenaxis-pd zero; do
    nice -n 10 sc-baselines evaluate --env "$env" --policy "$policy" --episodes 1 --seed 0 \
      --out "$out/MultiTargetPointing-$version/$policy" --force
  done
  for policy in scp-lqr scp-openloop eigenaxis-pd; do
    nice -n 10 sc-baselines evaluate --env "$env" --policy "$policy" --episodes 1 --seed 0 \
      --env-kwargs '{"inertia_mismatch": "thesis"}' \
      --out "$out/MultiTargetPointing-$version-mismatch/$policy" --force
  done
done
