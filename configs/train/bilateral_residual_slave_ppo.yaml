# Residual PPO on the slave side only, plain SMC master, training distribution (randomized).
# integrate: own (the SMC integrates its own output; see agents/residual.py).
# Measured (training seed 1, one torch thread, 2 cores): 2.0M env steps, 110 s wall, 76 CPU s.
# Evaluation seeds 1000000-1000099 of randomized: cost 10.48 (SMC 10.58), IQM 8.23 (SMC 4.73),
# better than the SMC on 4/100; sponge 8.93 (4.27), steel 10.22 (5.18), 0/100 each; heldout:
# 209.0 (SMC 209.6), IQM 34.1 (32.3), 19/100.
name: bilateral_residual_slave_ppo
task: bilateral
scenario: randomized
algo:
  name: ppo
  learning_rate: 1.0e-4
  n_steps: 256
  batch_size: 2048
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}
train: {total_timesteps: 2000000, num_envs: 32, seed: 1, torch_threads: 1,
        checkpoint_freq: 500000}
normalize: {obs: true, reward: true}
residual: {enabled: true, base: smc, authority: 0.2, integrate: own, side: slave}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [sponge, steel, heldout]}
