scenario: randomized
env: {}
algo:
  name: sac
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  gamma: 0.99
  ent_coef: auto_0.01
  policy_kwargs:
    net_arch:
    - 256
    - 256
    log_std_init: -3.0
train:
  total_timesteps: 500000
  num_envs: 16
  seed: 1
  torch_threads: 1
  checkpoint_freq: 250000
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
  clip_reward: 10.0
  reward_floor: true
residual:
  enabled: true
  base: smc
  authority: 0.2
  integrate: own
  side: both
team:
  mode: none
  fixed: smc
eval:
  validation_episodes: 32
  validation_freq: 100000
  final_episodes: 100
  final_scenarios:
  - heldout
name: contact_residual_sac
task: contact
