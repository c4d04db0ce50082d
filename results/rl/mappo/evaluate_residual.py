"""Evaluate a residual MAPPO run on the multi-agent phasing env exactly as
``sc-baselines evaluate --policy sb3:PATH`` evaluates a policy, with each agent's action
composed as in training (``baselines.policies.residual_multiagent.ResidualPassivityController``
around ``SB3Policy(PATH)``), until ``sb3:PATH`` re-applies a run's residual reference itself.

    python results/rl/mappo/evaluate_residual.py --env ID --model PATH --episodes N --seed S \
        --out DIR [--env-kwargs JSON]
"""

from __future__ import annotations

import argparse
import json
from unittest import mock

from baselines.evaluation import evaluate as evaluation
from baselines.policies.residual_multiagent import ResidualPassivityController
from baselines.policies.sb3 import SB3Policy


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--env", required=True)
    parser.add_argument("--model", required=True)
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True)
    parser.add_argument("--env-kwargs", type=json.loads, default=None)
    args = parser.parse_args()
    name = f"residual-passivity+sb3:{args.model}"

    def make_policy(policy_name, env_id, **kwargs):
        return ResidualPassivityController(SB3Policy(args.model))

    with mock.patch.object(evaluation, "make_policy", make_policy), \
            mock.patch.object(evaluation, "check_policy_name", lambda *a, **k: None,
                              create=True):
        result = evaluation.evaluate(args.env, name, args.episodes, args.seed, args.out,
                                     env_kwargs=args.env_kwargs, progress=False)
    print(result)


if __name__ == "__main__":
    main()
