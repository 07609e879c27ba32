# Residual PPO on the tuned SMC, contact task, training distribution (randomized).
# integrate: own (the SMC integrates its own output; see agents/residual.py).
# Measured (training seed 1, one torch thread, 2 cores): 2.0M env steps, 133 s wall, 64 CPU s.
# Evaluation seeds 1000000-1000099 of randomized: cost 3.653 (SMC 3.641), IQM 2.564 (2.570),
# better than the SMC on 69/100 by tiny margins; heldout: 17.46 (SMC 16.89), 41/100.
# Seeds 2 and 3: randomized 3.643 and 3.640 (64/100, 77/100 better); heldout 17.38 and 17.34
# (34/100, 50/100); about 60 CPU s each.
name: contact_residual_ppo
task: contact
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
residual: {enabled: true, base: smc, authority: 0.2, integrate: own, side: both}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [heldout]}
