# Residual PPO trained where the SMC is weakest: the training distribution plus 0-2 steps of
# measurement delay (heldout has the same delays). Scored against the SMC and against the SMC
# re-tuned on the same distribution (docs/training.md).
# Measured (training seed 1, one torch thread, 2 cores): 2.0M env steps, 96 s wall, 63 CPU s.
# Evaluation seeds of randomized-delay: cost 7.668 (SMC 7.717, smc-delay 6.487), better than the
# SMC on 44/100; heldout: 16.93 (SMC 16.89, smc-delay 14.90), 45/100.
name: contact_residual_ppo_delay
task: contact
scenario: randomized-delay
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
residual: {enabled: true, base: smc, authority: 0.2, integrate: own, side: both}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [heldout]}
