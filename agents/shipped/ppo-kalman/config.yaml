algo: ppo
timesteps: 4000000
seed: 0
env_kwargs:
  observation: kalman
  reward_weights:
    rattle: 0.45
hyperparams:
  n_steps: 512
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: '{''net_arch'': [64, 64], ''log_std_init'': -1.0}'
  n_envs: 16
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
training_seeds:
- 0
- 15
validation_seeds:
- 900000
- 900015
versions:
  python: 3.11.7
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
package_version: 0.1.0
env_id: MRQuarterCar-v0
fingerprint: 66b7cd259a1d
command: 'mr-suspension train --algo ppo --timesteps 4000000 --seed 0 --env-kwargs
  {"observation": "kalman", "reward_weights": {"rattle": 0.45}} --eval-freq 200000
  --checkpoint-freq 1000000 --out runs/new-b --no-progress'
