scenario: sponge
env: {}
algo:
  name: td3
  learning_rate: 0.001
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  action_noise_std: 0.1
  gamma: 0.99
  policy_kwargs:
    net_arch:
    - 256
    - 256
train:
  total_timesteps: 1000000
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
  enabled: false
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
  - steel
  - heldout
name: bilateral_td3
task: bilateral
