# Pure PPO on the contact task, paper plant at the RL rate (nominal, no force limit).
# Measured (training seed 1, one torch thread, 2 cores): 6.0M env steps, 303 s wall, 176 CPU s.
# Evaluation seeds 1000000-1000099 of nominal: cost 2.48 (SMC 0.384), track_rmse 2.47 mm
# (SMC 0.38 mm), better than the SMC on 0/100; heldout: cost 110.2 (SMC 16.9), 1/100.
# Seeds 2 and 3: track_rmse 4.74 and 4.12 mm, heldout cost 80.9 and 153.8 (167-172 CPU s each).
name: contact_ppo
task: contact
scenario: nominal
algo:
  name: ppo
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
train: {total_timesteps: 6000000, num_envs: 32, seed: 1, torch_threads: 1,
        checkpoint_freq: 500000}
normalize: {obs: true, reward: true}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [heldout]}
