"""Expert demonstrations: reference rollouts recorded as Minari datasets
(``sc-baselines demos``, ``baselines.demos.record``) and read back (``load_demonstrations``,
e.g. for behaviour cloning in ``training.bc``); ids, roots and Minari's environment variable
in ``baselines.demos.datasets``."""

from baselines.demos.datasets import check_dataset_id, load_demonstrations, minari_root
from baselines.demos.record import DemosFailed, DemosResult, record_demonstrations

__all__ = ["DemosFailed", "DemosResult", "check_dataset_id", "load_demonstrations",
           "minari_root", "record_demonstrations"]
