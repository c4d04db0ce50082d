#!/usr/bin/env bash
# Regenerates results/rl/: records the demonstration datasets of results/rl/runs.yml that
# are missing (into results/rl/demos/, as `sc-baselines demos` does), trains every agent of
# the table (3 seeds per env), evaluates the final models on the seeds and episode counts of the committed reference
# benchmark run, writes the reports and summary.json. A thin wrapper of the pipeline:
#
#   bash results/rl/run.sh [all] [FLAGS]  # all of it: about 2 h on 2 cores (JOBS=2 runs two
#                                         # trainings at a time; MultiTargetPointing is 3.6M steps)
#   bash results/rl/run.sh report         # only the reports and summary.json, from the
#                                         # committed evaluations and learning curves
#
# which is `python -m training.pipeline --stage all|report --jobs $JOBS FLAGS` (FLAGS: e.g.
# --backend ray --address auto, --only Slew-v0; see training/pipeline.py; its other stages,
# datasets, train and evaluate, run alone with `python -m training.pipeline --stage NAME`).
# Run from the repository root with the project installed (pip install -e ".[all]"; a
# bc-finetuned row needs the offline extra's minari).
# Model files (*.zip, *.pkl, checkpoints) and the datasets' HDF5 files are not committed;
# config.yml, command.txt, versions.json, evaluations.npz and pipeline.json of every run
# are, and each dataset's metadata.json. A dataset present with the table's settings is
# kept; one recorded otherwise is an error (exit 2) naming what differs, never reused. A run whose directory
# already holds a model is skipped; one with checkpoints but no model resumes from its last
# checkpoint; one with neither (a fresh clone) is trained from scratch, overwriting its
# committed records, and its evaluation is redone. Training is deterministic per seed on one
# machine, so the records come back the same up to floating-point differences between CPUs.
set -euo pipefail
case "${1:-all}" in
    all|report) stage="${1:-all}"; shift $(( $# > 0 ? 1 : 0 )) ;;
    *) echo "results/rl/run.sh: unknown argument '$1' (expected nothing, 'all' or 'report')" >&2
       exit 2 ;;
esac
exec python -m training.pipeline --runs-table results/rl/runs.yml --stage "$stage" \
    --jobs "${JOBS:-2}" "$@"
