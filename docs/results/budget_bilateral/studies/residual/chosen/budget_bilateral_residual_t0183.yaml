scenario: randomized
env: {}
algo:
  name: ppo
  learning_rate: 0.0009532180911488975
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
    log_std_init: -1.051021854043998
train:
  total_timesteps: 500000
  num_envs: 32
  seed: 900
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
  authority: 0.08086659250394729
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
  - sponge
  - steel
  - heldout
name: budget_bilateral_residual_t0183
task: bilateral
