# TD3 on MRQuarterCar-v0 (rl-zoo3's hyper-parameter format).
# `mr-suspension train --algo td3`; or
# `python -m rl_zoo3.train --algo td3 --env MRQuarterCar-v0 --gym-packages mr_suspension_env --conf-file agents/hyperparams/td3.yml`.
MRQuarterCar-v0:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

