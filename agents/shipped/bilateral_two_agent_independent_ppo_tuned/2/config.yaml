scenario: sponge
env: {}
algo:
  name: ppo
  learning_rate: 0.00020697584937280067
  n_steps: 256
  batch_size: 4096
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.1
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -1.229630443454738
train:
  total_timesteps: 12000000
  num_envs: 32
  seed: 2
  torch_threads: 1
  checkpoint_freq: 1000000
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
  mode: independent
  fixed: smc
eval:
  validation_episodes: 32
  validation_freq: 500000
  final_episodes: 100
  final_scenarios: []
name: bilateral_two_agent_independent_ppo_tuned
task: bilateral
