algo: ppo
timesteps: 2500000
seed: 0
env_kwargs:
  observation: kalman
hyperparams:
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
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
command: 'mr-suspension train --algo ppo --timesteps 2500000 --seed 0 --env-kwargs
  {"observation": "kalman"} --eval-freq 100000 --checkpoint-freq 500000 --out runs
  --no-progress'
