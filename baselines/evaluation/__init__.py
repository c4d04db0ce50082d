"""Evaluation of policies on envs, the benchmark suite, reports and statistics."""
