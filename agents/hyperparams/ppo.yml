# PPO on MRQuarterCar-v0 (rl-zoo3's hyper-parameter format: one entry per environment id).
# `mr-suspension train --algo ppo` reads this file; so does
# `python -m rl_zoo3.train --algo ppo --env MRQuarterCar-v0 --gym-packages mr_suspension_env --conf-file agents/hyperparams/ppo.yml`.
# 16 cars, 512 steps each per rollout (8192 transitions; a car's 20 s episode spans 3.9
# rollouts), a learning rate falling linearly to 0 (the road's randomness makes the gradient
# noisy: the larger batch and the falling rate let the policy settle); observation and reward
# normalisation (the observations are already scaled to about unit size, the reward's scale
# drifts with the road).
MRQuarterCar-v0:
  n_envs: 16
  n_timesteps: !!float 4e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}"
  n_steps: 512
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"

