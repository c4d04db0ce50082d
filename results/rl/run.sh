#!/usr/bin/env bash
# Regenerates results/rl/: trains every agent (3 seeds per env), evaluates the final models
# on the seeds and episode counts of the committed reference benchmark run, writes the reports.
#
#   bash results/rl/run.sh [all]     # all of it: about 2 h on 2 cores (JOBS=2 runs two
#                                    # trainings at a time; MultiTargetPointing is 3.6M steps)
#   bash results/rl/run.sh report    # only the reports, from the committed evaluations and
#                                    # learning curves (seconds)
#
# Run from the repository root with the project installed (pip install -e ".[all]").
# Hyperparameters: the TUNED entries of training/hyperparams/ppo.yml (see results/rl/tuning/).
# Model files (*.zip, *.pkl, checkpoints) are not committed; config.yml, command.txt,
# versions.json and evaluations.npz of every run are. A run whose directory already holds a
# model is skipped; one with checkpoints but no model resumes from its last checkpoint; one
# with neither (a fresh clone) is trained from scratch, overwriting its committed records,
# and its evaluation is redone. Training is deterministic per seed on one machine, so the
# records come back the same up to floating-point differences between CPUs.
set -euo pipefail
case "${1:-all}" in
    all|report) ;;
    *) echo "results/rl/run.sh: unknown argument '$1' (expected nothing, 'all' or 'report')" >&2
       exit 2 ;;
esac

REF=results/bench/20261213T015848Z   # reference and baseline policies on the same seeds
TRAIN=results/rl/train
EVAL=results/rl/eval
JOBS=${JOBS:-2}

# slug | env id | algo | steps per seed | training evaluation flags | evaluation flags
RUNS=(
  "Slew-v0|sc_envs/Slew-v0|ppo|1200000|--eval-freq 50000 --eval-episodes 10|--episodes 10 --seed 0"
  "MultiTargetPointing-v0|sc_envs/MultiTargetPointing-v0|ppo|3600000|--eval-freq 100000 --eval-episodes 1|--episodes 1 --seed 0"
  "OrbitRaise-v0|sc_envs/OrbitRaise-v0|ppo|1200000|--eval-freq 50000 --eval-episodes 3|--episodes 5 --seed 0"
  "areostationary_phasing_v0|areostationary_phasing_v0|ppo|2000000|--eval-freq 500000 --eval-episodes 1|--episodes 1 --seed 0"
)

train_one() {  # slug env algo steps flags seed
    local out="$TRAIN/$1/$3-seed$6" resume=""
    [[ -f "$out/model.zip" ]] && return 0
    if compgen -G "$out/checkpoints/*.zip" > /dev/null; then
        resume="--resume"
    else  # a fresh clone holds only the committed records: train from scratch over them
        rm -f "$out/config.yml" "$out/command.txt" "$out/versions.json" "$out/evaluations.npz"
    fi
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
            model="$TRAIN/$slug/$algo-seed$seed/model.zip"
            # an evaluation older than its model (retrained, e.g. in a fresh clone) is redone
            [[ -f "$out/summary.json" && ! "$model" -nt "$out/summary.json" ]] && continue
            rm -rf "$out"
            sc-baselines evaluate --env "$env" \
                --policy "sb3:$model" $evalflags --out "$out"
        done
    done
fi

sc-baselines report --runs "$REF/Slew-v0" "$REF/MultiTargetPointing-v0" "$REF/OrbitRaise-v0" \
    "$REF/areostationary_phasing_v0" "$EVAL" --training-runs "$TRAIN" --out results/rl/report
