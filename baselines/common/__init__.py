"""Small single-purpose helpers shared by the baselines, the CLI and the training scripts."""
