"""Clone a demonstration dataset into a fresh PPO agent (``training.bc``) and evaluate the
network alone against the policy that recorded the dataset, with ``sc-baselines evaluate``.

    python results/demos/bc_check.py --dataset sc_envs/slew-scp-lqr-v0 --data-path DIR \\
        --episodes 30 --seed 100 --out OUT

The agent is built as ``python -m training.train --algo ppo`` builds it from
``training/hyperparams/ppo.yml`` (the env's entry: network, VecNormalize, reward wrappers,
gamma) with ``--seed 0``, cloned with ``pretrain_from_dataset``'s defaults (or ``--epochs``),
and saved as OUT/bc/model.zip with its frozen ``vecnormalize.pkl``; no RL step is taken.
Both it (``sb3:OUT/bc``) and the dataset's policy are then evaluated on seeds
S..S+N-1 (choose seeds outside the dataset's) into OUT/eval-bc and OUT/eval-reference;
OUT/bc_check.json holds the cloning's stats, both evaluations' success rates, main-metric
means (over the successful episodes where the registry's metric counts only those) and
mean returns, and the wall times.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch

from baselines.common.jsonio import write_json
from baselines.demos import load_demonstrations
from baselines.evaluation.evaluate import evaluate
from sc_envs import ENVS
from training.bc import pretrain_from_dataset
from training.envs import make_monitored_vec_env
from training.hyperparameters import default_hyperparams_path, load_entry, resolve_hyperparams


def _model(env_id: str, n_envs: int):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    raw, _ = load_entry(default_hyperparams_path("ppo"), env_id)
    hp = resolve_hyperparams(raw, "ppo")
    venv = make_monitored_vec_env(env_id, n_envs or hp.n_envs, 0, {}, multi_agent=False,
                                  wrappers=hp.env_wrappers)
    if hp.normalize_kwargs is not None:
        venv = VecNormalize(venv, **hp.normalize_kwargs)
    return PPO(hp.policy, venv, seed=0, device="cpu", **hp.algo_kwargs), hp


def _mean(rows: list, name: str, successful_only: bool):
    values = [float(r[name]) for r in rows if name in r and (r["success"] or not successful_only)]
    return sum(values) / len(values) if values else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--data-path", default=None)
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=100)
    parser.add_argument("--epochs", type=int, default=None)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    dataset = load_demonstrations(args.dataset, args.data_path)
    meta = dataset.storage.metadata["sc_envs"]
    env_id, reference = meta["env"], meta["policy"]["name"]
    model, hp = _model(env_id, 2)
    start = time.perf_counter()
    stats = pretrain_from_dataset(model, args.dataset, data_path=args.data_path, seed=0,
                                  env_wrappers=hp.env_wrappers, env_id=env_id,
                                  **({"epochs": args.epochs} if args.epochs else {}))
    bc_s = time.perf_counter() - start
    (args.out / "bc").mkdir(parents=True, exist_ok=True)
    model.save(args.out / "bc" / "model.zip")
    model.get_vec_normalize_env().save(str(args.out / "bc" / "vecnormalize.pkl"))
    metric, only = ENVS[env_id].main_metric.column, ENVS[env_id].main_metric.successful_only
    record = {"dataset": args.dataset, "env": env_id, "reference": reference,
              "main_metric": metric, "seeds": [args.seed, args.seed + args.episodes - 1],
              "bc": stats, "bc_wall_s": bc_s}
    for label, policy in (("bc", f"sb3:{args.out / 'bc'}"), ("reference", reference)):
        start = time.perf_counter()
        result = evaluate(env_id, policy, args.episodes, args.seed, args.out / f"eval-{label}",
                          overwrite=True, progress=False)
        record[label + "_eval"] = {"success_rate": result.summary["success_rate"],
                                   metric: _mean(result.rows, metric, only),
                                   "return": _mean(result.rows, "return", False),
                                   "wall_s": time.perf_counter() - start}
    write_json(args.out / "bc_check.json", record)
    print(f"{args.dataset}: BC network success {record['bc_eval']['success_rate']:.2f}, "
          f"{metric} {record['bc_eval'][metric]}; {reference} success "
          f"{record['reference_eval']['success_rate']:.2f}, {metric} "
          f"{record['reference_eval'][metric]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
