# Master and slave as two agents with one shared policy (agent indicator in the observation), sponge.
# Each agent trains on its own reward (r_master, r_slave; w_shared 0.5). total_timesteps counts
# agent steps: 12M agent steps are 6M simulated steps, the budget of bilateral_ppo.yaml.
# Measured (training seed 1, one torch thread, 2 cores): 12.0M agent steps (6.0M simulated), 294 s
# wall, 253 CPU s. Evaluation seeds 1000000-1000099 of sponge: pos_nrmse 1.03 %, force_nrmse
# 5.11 % (SMC 0.08 %, 2.49 %), cost 11.07 (SMC 4.27), better than the SMC on 0/100; steel 173.0
# (5.18), 0/100; randomized 293.8 (10.58), 1/100; heldout 280.7 (209.6), 20/100.
name: bilateral_two_agent_shared_ppo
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
team: {mode: shared}
eval: {validation_episodes: 16, validation_freq: 500000, final_episodes: 100,
       final_scenarios: [steel, randomized, heldout]}
