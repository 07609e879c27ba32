# Pure TD3 on the contact task, nominal scenario.
# Measured (training seed 1, one torch thread, 2 cores): 1.0M env steps, 523 s wall, 522 CPU s.
# Evaluation seeds 1000000-1000099 of nominal: cost 17.07 (SMC 0.384), track_rmse 16.7 mm,
# u_tv 4.1e4 unit/s (chattering), better than the SMC on 0/100; heldout: 232.5 (SMC 16.9), 0/100.
name: contact_td3
task: contact
scenario: nominal
algo:
  name: td3
  learning_rate: 1.0e-3
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  action_noise_std: 0.1
  gamma: 0.99
  policy_kwargs: {net_arch: [256, 256]}
train: {total_timesteps: 1000000, num_envs: 16, seed: 1, torch_threads: 1,
        checkpoint_freq: 250000}
normalize: {obs: true, reward: true}
eval: {validation_episodes: 16, validation_freq: 100000, final_episodes: 100,
       final_scenarios: [heldout]}
