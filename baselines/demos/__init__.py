"""Expert demonstrations: reference rollouts recorded as Minari datasets
(``sc-baselines demos``) and read back (``load_demonstrations``, e.g. for behaviour cloning
in ``training.bc``)."""

from baselines.demos.datasets import (
    DATASETS_ENV,
    check_dataset_id,
    dataset_dir,
    datasets_root,
    load_demonstrations,
    minari_root,
    require_minari,
)
from baselines.demos.record import (
    DemosFailed,
    DemosResult,
    check_demos_request,
    record_demonstrations,
)

__all__ = ["DATASETS_ENV", "DemosFailed", "DemosResult", "check_dataset_id",
           "check_demos_request", "dataset_dir", "datasets_root", "load_demonstrations",
           "minari_root", "record_demonstrations", "require_minari"]
