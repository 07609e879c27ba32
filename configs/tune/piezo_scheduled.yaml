# The gain-scheduled piezo hybrid's PPO settings on randomized, with the budget the SMC's gains
# get in piezo_smc.yaml (600 CPU-s, 32 validation episodes).
name: piezo_scheduled
task: piezo
scenario: randomized
train: configs/train/piezo_scheduled_ppo.yaml
set: ["train.total_timesteps=500000"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  schedule.bound: {low: 1.5, high: 8.0, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 32}
seed: 0
