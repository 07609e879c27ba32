# The gain-scheduled hybrid's PPO settings under measurement delay, with the budget the SMC's
# gains get in contact_smc_delay.yaml.
name: contact_scheduled_delay
task: contact
scenario: randomized-delay
train: configs/train/contact_scheduled_ppo_delay.yaml
set: ["train.total_timesteps=500000"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  schedule.bound: {low: 1.5, high: 8.0, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
