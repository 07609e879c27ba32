# The budget axis: the gain-scheduled hybrid with a recurrent policy (RecurrentPPO, an LSTM:
# memory of the delayed measurements), its settings and trial length searched.
name: budget_contact_delay_recurrent
task: contact
scenario: randomized-delay
train: ../../train/contact_scheduled_ppo_delay.yaml
set: ["algo.name=recurrent_ppo", "eval.validation_freq=125000"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  algo.policy_kwargs.lstm_hidden_size: {choices: [16, 32, 64]}
  schedule.bound: {low: 1.5, high: 8.0, log: true}
  train.total_timesteps: {choices: [250000, 500000, 1000000]}
budget: {cpu_seconds: 6000}
validation: {episodes: 32}
seed: 0
