"""Stable-Baselines3 training and evaluation for the MR suspension environment (the ``rl``
extra). Importing this package imports neither Stable-Baselines3 nor torch."""

#: The algorithms ``mr-suspension train`` runs.
ALGOS = ("ppo", "sac", "td3")
