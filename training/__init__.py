"""RL training scripts (stable-baselines3 through ``gym.make``) and hyperparameters."""
