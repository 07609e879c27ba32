# Pure TD3 on the bilateral task, sponge environment.
# Measured (training seed 1, one torch thread, 2 cores): 1.0M env steps, 545 s wall, 538 CPU s.
# Did not learn: on the evaluation seeds of sponge the slave never reaches the wall (pos_nrmse
# 104 %), cost 223.5 (SMC 4.27), 0/100; steel 223.5 (5.18); heldout 977.7 (209.6), 65 failures.
name: bilateral_td3
task: bilateral
scenario: sponge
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
       final_scenarios: [steel, heldout]}
