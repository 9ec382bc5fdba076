settings:
  sweep: /work/main/experiments/results/sweep
  timesteps: 1000000
  env_kwargs:
    observation: kalman
    reward_weights:
      rattle: 0.45
  design: {}
  hyperparams: null
  eval_freq: 200000
  n_eval: 16
  checkpoint_freq: 500000
  scenario: C@20
  scenarios: C@20,B@30,D@10
  controllers: all
  benchmark_seeds: 16
  episode_length: 20.0
  cpus_per_trial: 1
  command: 'mr-suspension sweep --out experiments/results/sweep --algos ppo --seeds
    3 --variants exact,randomised --timesteps 1000000 --env-kwargs {"observation":
    "kalman", "reward_weights": {"rattle": 0.45}} --eval-freq 200000 --checkpoint-freq
    500000 --cpus 2 --cpus-per-trial 1'
trials:
- algo: ppo
  seed: 0
  variant: exact
  point: ''
  overrides: &id001 {}
- algo: ppo
  seed: 1000
  variant: exact
  point: ''
  overrides: *id001
- algo: ppo
  seed: 2000
  variant: exact
  point: ''
  overrides: *id001
- algo: ppo
  seed: 0
  variant: randomised
  point: ''
  overrides: *id001
- algo: ppo
  seed: 1000
  variant: randomised
  point: ''
  overrides: *id001
- algo: ppo
  seed: 2000
  variant: randomised
  point: ''
  overrides: *id001
