# Master and slave as two agents with one policy each (independent PPO, trained simultaneously), sponge.
# Each agent trains on its own reward (r_master, r_slave; w_shared 0.5). total_timesteps counts
# agent steps: 12M agent steps are 6M simulated steps, the budget of bilateral_ppo.yaml.
# Measured (training seed 1, one torch thread, 2 cores): 12.0M agent steps (6.0M simulated), 398 s
# wall, 381 CPU s. Did not converge: validation cost swung between 62 and 6200 through training;
# the best model (62.4 at 5.1M agent steps) never brings the slave to the wall (no contact:
# pos_nrmse 11.1 %, force_nrmse undefined). Sponge and steel 62.4 (SMC 4.27, 5.18), 0/100;
# randomized 246.8 (10.58), 1/100; heldout 262.2 (209.6), 22/100. With learning_rate 1e-4
# (399 CPU s) it was worse: sponge 257.5, randomized 609.9 with 18 failures.
name: bilateral_two_agent_independent_ppo
task: bilateral
scenario: sponge
algo:
  name: ppo
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
train: {total_timesteps: 12000000, num_envs: 32, seed: 1, torch_threads: 1,
        checkpoint_freq: 1000000}
normalize: {obs: true, reward: true}
team: {mode: independent}
eval: {validation_episodes: 16, validation_freq: 500000, final_episodes: 100,
       final_scenarios: [steel, randomized, heldout]}
