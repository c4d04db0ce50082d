# The runs of results/rl/: read by `python -m training.pipeline` (training/pipeline_table.py
# documents every key). Paths are relative to this file's directory.
#
# Each row trains `algo` for `steps` env steps per seed into train/<slug>/<algo>-seed<S>/
# (`python -m training.train ... <train_flags>`), evaluates the final model into
# eval/<slug>/<algo>-seed<S>/ (`sc-baselines evaluate ... <eval_flags>`: the seeds and
# episode counts of the reference run) and is compared, in report/ and summary.json, with
# the reference policies of <reference>/<reference_run>/.
#
# kind: from-scratch (plain RL), residual (`--residual-on <base_policy>`: the reference's
# action plus a learned correction) or bc-finetuned (`--pretrain-bc <dataset>
# --pretrain-data-path <datasets_dir>`: cloned from demonstrations, then RL). From-scratch
# rows stay in every table; the others are additions.
#
# A row may set its own `reference: <bench run dir>` (e.g. the bench run of a new env
# version), used instead of the top-level one for that row in report/ and summary.json.
# Demonstrations: `datasets_dir:` (default demos) and a `datasets:` list, each entry
# {id, env, policy, episodes, seed, env_kwargs (optional)} recorded by the pipeline's first
# stage as `sc-baselines demos --env <env> --policy <policy> --episodes <episodes> --seed
# <seed> --out <id> --data-path <datasets_dir>` when missing; a bc-finetuned row's dataset
# must be listed there or present in datasets_dir (training/pipeline_datasets.py).
# goal: what the row's agent is judged against in summary.json (training/goals.py), the
# goals of issue 17 (areostationary's "above the zero policy" is read from the report).
# Hyperparameters: the TUNED entries of training/hyperparams/ppo.yml (see tuning/).
reference: ../bench/20261213T015848Z   # reference and baseline policies on the same seeds
train_dir: train
eval_dir: eval
report_dir: report
summary: summary.json
seeds: [0, 1, 2]
datasets_dir: demos
datasets:
  - {id: sc_envs/pointing-scp-lqr-v0, env: sc_envs/MultiTargetPointing-v0, policy: scp-lqr, episodes: 1, seed: 0}
  - {id: sc_envs/slew-scp-lqr-v0, env: sc_envs/Slew-v0, policy: scp-lqr, episodes: 30, seed: 0}
  - {id: sc_envs/slew-eigenaxis-pd-v0, env: sc_envs/Slew-v0, policy: eigenaxis-pd, episodes: 30, seed: 0}
runs:
  - slug: Slew-v0
    env: sc_envs/Slew-v0
    kind: from-scratch
    algo: ppo
    steps: 1200000
    train_flags: --eval-freq 50000 --eval-episodes 10
    eval_flags: --episodes 10 --seed 0
    goal: {max_ratio: 1.6, min_success_rate: 1.0}
  - slug: MultiTargetPointing-v0
    env: sc_envs/MultiTargetPointing-v0
    kind: from-scratch
    algo: ppo
    steps: 3600000
    train_flags: --eval-freq 100000 --eval-episodes 1
    eval_flags: --episodes 1 --seed 0
    goal: {max_ratio: 10}
  - slug: OrbitRaise-v0
    env: sc_envs/OrbitRaise-v0
    kind: from-scratch
    algo: ppo
    steps: 1200000
    train_flags: --eval-freq 50000 --eval-episodes 3
    eval_flags: --episodes 5 --seed 0
    goal: {max_ratio: 1.02, min_success_rate: 0.93}   # >= 14 of 15
  - slug: areostationary_phasing_v0
    env: areostationary_phasing_v0
    kind: from-scratch
    algo: ppo
    steps: 2000000
    train_flags: --eval-freq 500000 --eval-episodes 1
    eval_flags: --episodes 1 --seed 0
    goal: {max_mean: {satellite_lost: 0.34}}   # no loss in >= 2 of 3 seeds
  - slug: MultiTargetPointing-v0-bc-scp-lqr
    env: sc_envs/MultiTargetPointing-v0
    variant: MultiTargetPointing-v0
    reference_run: MultiTargetPointing-v0
    kind: bc-finetuned
    dataset: sc_envs/pointing-scp-lqr-v0
    algo: ppo
    steps: 400000
    train_flags: --eval-freq 50000 --eval-episodes 1 --hyperparams results/rl/bc/ppo_bc.yml
    eval_flags: --episodes 1 --seed 0
    goal: {max_ratio: 3}
  - slug: Slew-v0-bc-scp-lqr
    env: sc_envs/Slew-v0
    variant: Slew-v0
    reference_run: Slew-v0
    kind: bc-finetuned
    dataset: sc_envs/slew-scp-lqr-v0
    algo: ppo
    steps: 600000
    seeds: [0]
    train_flags: --eval-freq 50000 --eval-episodes 10 --hyperparams results/rl/bc/ppo_bc.yml
    eval_flags: --episodes 10 --seed 0
    goal: {max_ratio: 1.2, min_success_rate: 1.0}
  - slug: Slew-v0-bc-eigenaxis-pd
    env: sc_envs/Slew-v0
    variant: Slew-v0
    reference_run: Slew-v0
    kind: bc-finetuned
    dataset: sc_envs/slew-eigenaxis-pd-v0
    algo: ppo
    steps: 600000
    train_flags: --eval-freq 50000 --eval-episodes 10 --hyperparams results/rl/bc/ppo_bc.yml
    eval_flags: --episodes 10 --seed 0
    goal: {max_ratio: 1.2, min_success_rate: 1.0}
  - slug: MultiTargetPointing-v0-mismatch-residual-scp-lqr
    env: sc_envs/MultiTargetPointing-v0
    variant: MultiTargetPointing-v0-mismatch
    env_kwargs: {inertia_mismatch: thesis}
    reference_run: MultiTargetPointing-v0-mismatch
    reference: ../bench/mtp-mismatch/run
    kind: residual
    base_policy: scp-lqr
    algo: ppo
    steps: 1200000
    train_flags: --eval-freq 100000 --eval-episodes 1 --hyperparams results/rl/residual/ppo_residual.yml
    eval_flags: --episodes 1 --seed 0
    goal: {max_ratio: 0.5, min_mean: {targets_hit: 190}}
  - slug: OrbitRaise-v1
    env: sc_envs/OrbitRaise-v1
    reference: ../bench/orbit-raise-v1/bench
    kind: from-scratch
    algo: ppo
    steps: 1200000
    train_flags: --eval-freq 50000 --eval-episodes 3
    eval_flags: --episodes 5 --seed 0
    goal: {max_ratio: 1.02, min_success_rate: 0.93}   # OrbitRaise-v0's
  - slug: MultiTargetPointing-v1
    env: sc_envs/MultiTargetPointing-v1
    reference: ../bench/multi-target-pointing-v1
    kind: from-scratch
    algo: ppo
    steps: 2500000
    train_flags: --eval-freq 100000 --eval-episodes 1
    eval_flags: --episodes 1 --seed 0
    goal: {max_ratio: 10}   # MultiTargetPointing-v0's
