# The gain-scheduled hybrid under measurement delay with an observation history in the search:
# with d steps of delay the state includes the last d actions, so the study may give the policy
# the last 2 or 4 observations and actions (docs/training.md#memory-an-observation-history). The
# space and budget of contact_scheduled_delay.yaml otherwise, the SMC's budget in
# contact_smc_delay.yaml.
name: contact_scheduled_delay_memory
task: contact
scenario: randomized-delay
train: configs/train/contact_scheduled_ppo_delay.yaml
set: ["train.total_timesteps=500000"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  schedule.bound: {low: 1.5, high: 8.0, log: true}
  memory.history: {choices: [0, 2, 4]}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
