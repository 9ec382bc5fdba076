algo: ppo
timesteps: 1000000
seed: 2000
env_kwargs:
  observation: kalman
  reward_weights:
    rattle: 0.45
  randomise: true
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
- 2000
- 2015
validation_seeds:
- 900000
- 900015
eval_freq: 200000
checkpoint_freq: 500000
versions:
  python: 3.11.7
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
command: 'mr-suspension sweep --out experiments/results/sweep --algos ppo --seeds
  3 --variants exact,randomised --timesteps 1000000 --env-kwargs {"observation": "kalman",
  "reward_weights": {"rattle": 0.45}} --eval-freq 200000 --checkpoint-freq 500000
  --cpus 2 --cpus-per-trial 1'
timesteps_trained: 1007616
