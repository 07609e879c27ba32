# Residual SAC on the tuned bilateral SMC, both sides, training distribution (randomized).
# Measured (training seed 1, one torch thread, 2 cores): 0.5M env steps, 360 s wall, 352 CPU s.
# Evaluation seeds 1000000-1000099 of randomized: cost 6.65 (SMC 10.58), IQM 5.63 (SMC 4.73),
# better than the SMC on 32/100; sponge 8.77 (4.27), steel 21.09 (5.18), 0/100 each; heldout:
# 72.8 (SMC 209.6), IQM 33.7 (32.3), 38/100.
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
