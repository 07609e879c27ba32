# Pure PPO on the bilateral task, both actuators, sponge environment.
# Measured (training seed 1, one torch thread, 2 cores): 6.0M env steps, 213 s wall, 189 CPU s.
# Evaluation seeds 1000000-1000099 of sponge: pos_nrmse 1.27 %, force_nrmse 2.42 % (SMC 0.08 %,
# 2.40 %), cost 6.13 (SMC 4.27), better than the SMC on 0/100; steel: 141.7 (SMC 5.18), 0/100;
# heldout: 128 (SMC 209.6, inflated by its failures; IQM 116.9 against 32.3), 26/100.
name: bilateral_ppo
task: bilateral
scenario: sponge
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
       final_scenarios: [steel, heldout]}
