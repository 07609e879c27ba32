# A mixed team: a learned slave with the SMC's master half (team.fixed: smc), sponge.
# The slave trains on its own reward (r_slave, w_shared 0.5); 6M simulated steps, the budget
# of bilateral_ppo.yaml.
# Measured (training seed 1, one torch thread, 2 cores): 6.0M steps, 277 s wall, 217 CPU s.
# Evaluation seeds 1000000-1000099 of sponge: pos_nrmse 0.14 %, force_nrmse 7.9 % (SMC 0.08 %,
# 2.49 %), cost 23.7 (SMC 4.27), better than the SMC on 0/100; steel 116.1 (5.18), 0/100;
# randomized 88.6 (10.58), 3/100; heldout 332.7 (209.6), 13/100.
name: bilateral_learned_slave_smc_master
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
team: {mode: slave, fixed: smc}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [steel, randomized, heldout]}
