# Pure SAC on the bilateral task, sponge environment.
# Measured (training seed 1, one torch thread, 2 cores): 1.0M env steps, 750 s wall, 744 CPU s.
# Evaluation seeds 1000000-1000099 of sponge: pos_nrmse 12.3 %, force_nrmse 35.6 % (SMC 0.08 %,
# 2.40 %), cost 68.05 (SMC 4.27), 0/100; steel 169.8 (5.18); heldout 745.6 (209.6), 28 failures.
name: bilateral_sac
task: bilateral
scenario: sponge
algo:
  name: sac
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  policy_kwargs: {net_arch: [256, 256]}
train: {total_timesteps: 1000000, num_envs: 16, seed: 1, torch_threads: 1,
        checkpoint_freq: 250000}
normalize: {obs: true, reward: true}
eval: {validation_episodes: 16, validation_freq: 100000, final_episodes: 100,
       final_scenarios: [steel, heldout]}
