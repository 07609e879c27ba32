# Residual SAC on the tuned SMC, contact task, training distribution (randomized).
# Measured (training seed 1, one torch thread, 2 cores): 0.5M env steps, 366 s wall, 352 CPU s.
# Evaluation seeds 1000000-1000099 of randomized: cost 3.864 (SMC 3.641), IQM 2.593 (2.570),
# better than the SMC on 53/100; heldout: 17.46 (SMC 16.89), IQM 11.51 (11.63), 56/100.
name: contact_residual_sac
task: contact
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
       final_scenarios: [heldout]}
