# contact_ppo with the settings `smc-gym tune configs/tune/contact_ppo.yaml` chose in 1292 CPU-s
# (38 trials of 2M steps), trained for the target's budget of 10 CPU-minutes (12M steps).
name: contact_ppo_tuned
task: contact
scenario: nominal
algo:
  name: ppo
  learning_rate: 0.00021233444686061164
  gamma: 0.995
  n_epochs: 10
  policy_kwargs: {log_std_init: -1.3081913490047161}
train: {total_timesteps: 12000000}
memory: {history: 4}
