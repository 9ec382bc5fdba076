algo: ppo
timesteps: 0
seed: 0
env_kwargs:
  observation: kalman-wk
  preview: true
episode_length: 20.0
hyperparams:
  policy: MlpPolicy
  policy_kwargs: '{''net_arch'': [64, 64], ''log_std_init'': -1.0}'
  normalize:
    norm_obs: true
    norm_reward: false
imitation:
  expert:
    NMPC:
      horizon: 0.4
      replan: 0.1
      iterations: 10
      deflection: 0.1
      tyre_load: 0.0
      preview: true
      memory: true
  roads: 64
  demonstration_steps: 128000
  epochs: 60
  learning_rate: 0.001
  batch_size: 256
  seconds: 237.0
training_seeds:
- 0
- 63
validation_seeds:
- 900000
- 900007
versions:
  python: 3.11.7
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
package_version: 0.1.0
env_id: MRQuarterCar-v0
fingerprint: 66b7cd259a1d
command: mr-suspension imitate --out agents/shipped/nmpc-imitation
