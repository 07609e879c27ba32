scenario: randomized
env: {}
algo:
  name: ppo
  learning_rate: 7.053336856870642e-05
  n_steps: 256
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -0.1272010165318644
train:
  total_timesteps: 500000
  num_envs: 32
  seed: 1
  torch_threads: 1
  checkpoint_freq: 500000
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
  clip_reward: 10.0
  reward_floor: true
residual:
  enabled: true
  base: smc
  authority: 0.09496956200296372
  integrate: own
  side: both
team:
  mode: none
  fixed: smc
eval:
  validation_episodes: 32
  validation_freq: 250000
  final_episodes: 100
  final_scenarios:
  - heldout
name: budget_piezo_residual_t0072
task: piezo
