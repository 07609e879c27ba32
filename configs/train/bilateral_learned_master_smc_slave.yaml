# A mixed team: a learned master with the SMC's slave half (team.fixed: smc), sponge.
# The master trains on its own reward (r_master, w_shared 0.5); 6M simulated steps, the budget
# of bilateral_ppo.yaml.
# Measured (training seed 1, one torch thread, 2 cores): 6.0M steps, 227 s wall, 227 CPU s.
# Evaluation seeds 1000000-1000099 of sponge: pos_nrmse 0.080 %, force_nrmse 2.15 % (SMC 0.082 %,
# 2.49 %), cost 3.458 (SMC 4.268), better than the SMC on 100/100 (score IQM 1.233 [1.228,
# 1.238]); it does not transfer: steel 11.27 (5.18), 0/100; randomized 78.7 (10.58), 5/100;
# heldout 109.4 (209.6, inflated by the SMC's failures; IQM 98.9 against 32.3), 26/100.
# Seeds 2 and 3: sponge 3.522 and 3.443, 100/100 better each (228, 220 CPU s). The SMC
# re-tuned for sponge alone (smc-sponge, training seeds) costs 2.57 there: cheaper than every
# seed of this config on all 100 evaluation seeds.
name: bilateral_learned_master_smc_slave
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
team: {mode: master, fixed: smc}
eval: {validation_episodes: 16, validation_freq: 250000, final_episodes: 100,
       final_scenarios: [steel, randomized, heldout]}
