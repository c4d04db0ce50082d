"""What a training run reports while it runs: SB3's progress log as CSV (and TensorBoard
events with ``--tensorboard-log``), the notice that the step count was rounded up to whole
rollouts, and a progress line for a log file.

- ``run_logger``: SB3's own ``Logger`` with its ``csv`` and ``tensorboard`` output formats
  (``stable_baselines3.common.logger.make_output_format``, what ``configure`` builds), set on
  the model before ``learn``. The CSV goes into the run directory (``progress.csv``; a resumed
  run writes ``progress_from_<steps>.csv`` beside it, since SB3's CSV writer starts its file
  afresh), the events into ``<DIR>/<run directory name>`` (a resumed run adds an event file
  there, which TensorBoard reads as one curve). A model given its own logger also keeps SB3
  from making an empty ``SB3-<timestamp>`` directory in the system's temporary directory.
- ``rounded_total``: SB3 trains while ``num_timesteps < total``, one whole rollout (PPO:
  ``n_steps`` x envs) or collection step (off-policy: ``train_freq`` steps x envs) at a time,
  so a budget that is not a multiple ends above it; ``rounding_notice`` says so in one line.
- ``ProgressLineCallback``: when stdout is not a terminal (a batch job's log) there is no
  progress bar; instead one line every ``interval_s`` seconds on stdout (steps, percent,
  rate, time left) and one at the end.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TextIO

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger, make_output_format

__all__ = ["PROGRESS_CSV", "ProgressLineCallback", "progress_csv_name", "rounded_total",
           "rounding_notice", "run_logger", "tensorboard_dir"]

#: The CSV progress log of a run started from step 0, in the run directory.
PROGRESS_CSV = "progress.csv"
def progress_csv_name(start_timesteps: int) -> str:
    """``progress.csv`` for a run from step 0, ``progress_from_<N>.csv`` for one resumed at N."""
    return PROGRESS_CSV if start_timesteps == 0 else f"progress_from_{start_timesteps}.csv"


def tensorboard_dir(tensorboard_log: Path, out_dir: Path) -> Path:
    """Where the events of the run in ``out_dir`` go: ``<tensorboard_log>/<out_dir name>``."""
    return Path(tensorboard_log) / Path(out_dir).resolve().name


def run_logger(out_dir: Path, start_timesteps: int, tensorboard_log: Path | None,
               verbose: int) -> Logger:
    """SB3's logger of a run: CSV in ``out_dir``, TensorBoard events under
    ``tensorboard_log`` (None: none), SB3's stdout table with ``verbose`` >= 1."""
    suffix = progress_csv_name(start_timesteps)[len("progress"):-len(".csv")]
    formats = [make_output_format("csv", str(out_dir), suffix)]
    if tensorboard_log is not None:
        formats.append(make_output_format("tensorboard",
                                          str(tensorboard_dir(tensorboard_log, out_dir))))
    if verbose >= 1:
        formats.append(make_output_format("stdout", str(out_dir)))
    return Logger(folder=str(out_dir), output_formats=formats)


def _chunk(model) -> tuple[int, str]:
    """(steps SB3 adds to ``num_timesteps`` per learn-loop pass, how it is made up)."""
    n_envs = int(model.n_envs)
    n_steps = getattr(model, "n_steps", None)
    if n_steps is not None:  # on-policy: whole rollouts
        return int(n_steps) * n_envs, f"rollouts of n_steps {n_steps} x {n_envs} envs"
    train_freq = getattr(model, "train_freq", None)
    frequency = getattr(train_freq, "frequency", 1)
    unit = str(getattr(getattr(train_freq, "unit", None), "value", "step"))
    if unit != "step":  # episodes: the count depends on the episode lengths
        return n_envs, f"steps of {n_envs} envs"
    return int(frequency) * n_envs, f"collections of train_freq {frequency} x {n_envs} envs"


def rounded_total(model, start_timesteps: int, total_timesteps: int) -> int:
    """The step count ``model.learn`` will stop at when asked to go from ``start_timesteps``
    to ``total_timesteps`` (at least; episode-based ``train_freq`` can end later)."""
    chunk, _ = _chunk(model)
    remaining = total_timesteps - start_timesteps
    if remaining <= 0:
        return start_timesteps
    return start_timesteps + math.ceil(remaining / chunk) * chunk


def rounding_notice(model, start_timesteps: int, total_timesteps: int) -> str | None:
    """One line if training will end above ``total_timesteps``, else None."""
    final = rounded_total(model, start_timesteps, total_timesteps)
    if final == total_timesteps or final <= start_timesteps:
        return None
    _, made_of = _chunk(model)
    return (f"note: --timesteps {total_timesteps} is not a whole number of {made_of} from "
            f"step {start_timesteps}; training runs to {final} steps")


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}"


class ProgressLineCallback(BaseCallback):
    """One progress line every ``interval_s`` seconds, and one at the end, on ``stream``
    (default stdout): ``progress: 12288/100000 steps (12.3 %), 850 steps/s, 0:00:14 elapsed,
    0:01:43 left``."""

    def __init__(self, total_timesteps: int, interval_s: float = 60.0,
                 stream: TextIO | None = None) -> None:
        super().__init__()
        self.total = int(total_timesteps)
        self.interval_s = float(interval_s)
        self.stream = stream
        self._t0 = self._last = 0.0
        self._start_steps = 0

    def _line(self) -> str:
        steps = int(self.model.num_timesteps)
        elapsed = time.monotonic() - self._t0
        rate = (steps - self._start_steps) / elapsed if elapsed > 0 else 0.0
        left = (f", {_duration((self.total - steps) / rate)} left"
                if rate > 0 and steps < self.total else "")
        return (f"progress: {steps}/{self.total} steps ({100.0 * steps / self.total:.1f} %), "
                f"{rate:.0f} steps/s, {_duration(elapsed)} elapsed{left}")

    def _print(self) -> None:
        print(self._line(), file=self.stream or sys.stdout, flush=True)

    def _on_training_start(self) -> None:
        self._t0 = self._last = time.monotonic()
        self._start_steps = int(self.model.num_timesteps)

    def _on_step(self) -> bool:
        now = time.monotonic()
        if now - self._last >= self.interval_s:
            self._last = now
            self._print()
        return True

    def _on_training_end(self) -> None:
        self._print()
