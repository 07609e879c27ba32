# Pure TD3 on the bilateral task, sponge environment.
# Not measured yet beyond the smoke test of tests/test_train.py (no result to report).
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
