"""The policy protocol shared by every controller, classical or learned (docs/ARCHITECTURE.md).

It matches stable-baselines3's ``predict`` signature, so a trained SB3 model already satisfies
``predict``; ``PredictOnlyPolicy`` gives such an object the no-op ``reset`` the protocol asks
for. A policy that needs the model (a planner, a model-based controller) gets it in ``reset``
through an explicit public method of ``env.unwrapped``, never through private attributes.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Policy", "PredictOnlyPolicy"]


@runtime_checkable
class Policy(Protocol):
    """A controller: ``reset`` once per episode, then ``predict`` once per step."""

    def reset(self, env: Any, seed: int | None = None) -> None:
        """Prepare for an episode of ``env`` (read its model, plan); ``seed`` for any
        randomness of the policy itself."""
        ...

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for ``observation`` and the policy's next recurrent state (or ``None``)."""
        ...


class PredictOnlyPolicy:
    """Adapter for an object with an SB3-style ``predict`` (e.g. a trained model): no-op reset.

    ``predict`` is the model's own (same signature as ``Policy.predict``).

    Args:
        model: any object with ``predict(observation, state, episode_start, deterministic)``.
    """

    def __init__(self, model: Any) -> None:
        if not callable(getattr(model, "predict", None)):
            raise TypeError(f"PredictOnlyPolicy: {type(model).__name__} has no predict method")
        self.model = model
        self.predict = model.predict

    def reset(self, env: Any, seed: int | None = None) -> None:
        return None
