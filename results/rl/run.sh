#!/usr/bin/env bash
# Regenerates results/rl/: trains every agent (3 seeds per env), evaluates the final models
# on the seeds and episode counts of the committed reference benchmark run, writes the reports.
#
#   bash results/rl/run.sh           # all of it: about 3 h of one core per env (JOBS=2 runs
#                                    # two trainings at a time)
#   bash results/rl/run.sh report    # only the reports, from the committed evaluations and
#                                    # learning curves (seconds)
#
# Run from the repository root with the project installed (pip install -e ".[all]").
# Hyperparameters: the TUNED entries of training/hyperparams/ppo.yml (see results/rl/tuning/).
# Model files (*.zip, *.pkl, checkpoints) are not committed; config.yml, command.txt,
# versions.json and evaluations.npz of every run are. A run whose directory already holds a
# model is skipped; one with a config.yml but no model resumes from its last checkpoint.
set -euo pipefail

REF=results/bench/20261213T015848Z   # reference and baseline policies on the same seeds
TRAIN=results/rl/train
EVAL=results/rl/eval
JOBS=${JOBS:-2}

# slug | env id | algo | steps per seed | training evaluation flags | evaluation flags
RUNS=(
  "Slew-v0|sc_envs/Slew-v0|ppo|600000|--eval-freq 50000 --eval-episodes 10|--episodes 10 --seed 0"
  "MultiTargetPointing-v0|sc_envs/MultiTargetPointing-v0|ppo|1200000|--eval-freq 50000 --eval-episodes 1|--episodes 1 --seed 0"
  "OrbitRaise-v0|sc_envs/OrbitRaise-v0|ppo|1200000|--eval-freq 50000 --eval-episodes 3|--episodes 5 --seed 0"
  "areostationary_phasing_v0|areostationary_phasing_v0|ppo|2000000|--eval-freq 500000 --eval-episodes 1|--episodes 1 --seed 0"
)

train_one() {  # slug env algo steps flags seed
    local out="$TRAIN/$1/$3-seed$6" resume=""
    [[ -f "$out/model.zip" ]] && return 0
    [[ -f "$out/config.yml" ]] && resume="--resume"
    python -m training.train --env "$2" --algo "$3" --timesteps "$4" --seed "$6" \
        --out "$out" $5 --no-progress $resume
}
export -f train_one
export TRAIN

if [[ "${1:-all}" != report ]]; then
    for run in "${RUNS[@]}"; do
        IFS='|' read -r slug env algo steps flags _ <<< "$run"
        for seed in 0 1 2; do printf '%s|%s|%s|%s|%s|%s\n' "$slug" "$env" "$algo" "$steps" \
            "$flags" "$seed"; done
    done | xargs -P "$JOBS" -I{} bash -c \
        'IFS="|" read -r g e a s f d <<< "{}"; train_one "$g" "$e" "$a" "$s" "$f" "$d"'
    for run in "${RUNS[@]}"; do
        IFS='|' read -r slug env algo _ _ evalflags <<< "$run"
        for seed in 0 1 2; do
            out="$EVAL/$slug/$algo-seed$seed"
            [[ -f "$out/summary.json" ]] && continue
            sc-baselines evaluate --env "$env" \
                --policy "sb3:$TRAIN/$slug/$algo-seed$seed/model.zip" $evalflags --out "$out"
        done
    done
fi

sc-baselines report --runs "$REF/Slew-v0" "$REF/MultiTargetPointing-v0" "$REF/OrbitRaise-v0" \
    "$REF/areostationary_phasing_v0" "$EVAL" --training-runs "$TRAIN" --out results/rl/report
