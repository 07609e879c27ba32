# Residual SAC on the tuned bilateral SMC, both sides, training distribution (randomized).
# Not measured yet beyond the smoke test of tests/test_train.py (no result to report).
name: bilateral_residual_sac
task: bilateral
scenario: randomized
algo:
  name: sac
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  gamma: 0.99
  ent_coef: auto_0.01
  policy_kwargs: {net_arch: [256, 256], log_std_init: -3.0}
train: {total_timesteps: 500000, num_envs: 16, seed: 1, torch_threads: 1,
        checkpoint_freq: 250000}
normalize: {obs: true, reward: true}
residual: {enabled: true, base: smc, authority: 0.2, integrate: own, side: both}
eval: {validation_episodes: 16, validation_freq: 100000, final_episodes: 100,
       final_scenarios: [sponge, steel, heldout]}
