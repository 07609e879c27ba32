# Independent two-agent PPO (one actor-critic per agent, trained simultaneously) on `sponge`:
# the shipped settings never converged (validation cost swinging between 62 and 6200,
# docs/training.md#two-agents). Each agent's PPO is non-stationary while the other learns; a
# lower learning rate, less exploration noise and fewer epochs per rollout are the usual remedies,
# so the search is over those. Trials train 2M agent steps (1M simulated, about 65 CPU-s) with
# validations every 500k; 600 CPU-s, the budget of the bilateral studies.
# Trials bound the failure step's reward (normalize.reward_floor), which made pure PPO on
# contact learn (docs/training.md#the-reward-floor).
name: bilateral_two_agent_independent
task: bilateral
scenario: sponge
train: configs/train/bilateral_two_agent_independent_ppo.yaml
set: ["train.total_timesteps=2000000", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: -0.5}
  algo.n_epochs: {choices: [2, 5, 10]}
  algo.clip_range: {choices: [0.1, 0.2]}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
