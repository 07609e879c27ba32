# Independent two-agent PPO with the settings `smc-gym tune
# configs/tune/bilateral_two_agent_independent.yaml` chose in 608 CPU-s (7 trials of 2M agent
# steps, each with the reward floor), trained for bilateral_two_agent_independent_ppo.yaml's 12M
# agent steps (6M simulated). Measured results: docs/training.md#two-agents.
name: bilateral_two_agent_independent_ppo_tuned
task: bilateral
scenario: sponge
algo:
  name: ppo
  learning_rate: 0.00020697584937280067
  batch_size: 4096
  n_epochs: 10
  clip_range: 0.1
  policy_kwargs: {log_std_init: -1.229630443454738}
train: {total_timesteps: 12000000, checkpoint_freq: 1000000}
team: {mode: independent}
eval: {validation_freq: 500000, final_scenarios: []}
