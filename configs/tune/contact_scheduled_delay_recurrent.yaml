# The gain-scheduled hybrid under measurement delay with a recurrent policy (sb3-contrib's
# RecurrentPPO: an LSTM whose state restarts with each episode) in place of PPO's feed-forward
# one: with d steps of delay the state includes the last d actions, and an LSTM can carry them.
# The space of contact_scheduled_delay.yaml plus the LSTM's width, and the SMC's budget in
# contact_smc_delay.yaml. A RecurrentPPO step costs about 6x a PPO step here (65536 steps in
# 23 CPU-s against 500k in 31), so a trial is 250k steps, validated twice on the way.
name: contact_scheduled_delay_recurrent
task: contact
scenario: randomized-delay
train: configs/train/contact_scheduled_ppo_delay.yaml
set: ["algo.name=recurrent_ppo", "train.total_timesteps=250000", "eval.validation_freq=125000"]
space:
  algo.learning_rate: {low: 3.0e-5, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: 0.0}
  algo.policy_kwargs.lstm_hidden_size: {choices: [16, 32, 64]}
  schedule.bound: {low: 1.5, high: 8.0, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 16}
seed: 0
