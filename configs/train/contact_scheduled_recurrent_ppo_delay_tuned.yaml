# contact_scheduled_ppo_delay with a recurrent policy (RecurrentPPO, an LSTM whose state restarts
# with each episode) and the settings, LSTM width and bound that `smc-gym tune
# configs/tune/contact_scheduled_delay_recurrent.yaml` chose in 630 CPU-s (8 trials, 7
# complete); docs/results/delay.md scores it with five training seeds.
name: contact_scheduled_recurrent_ppo_delay_tuned
task: contact
scenario: randomized-delay
algo:
  name: recurrent_ppo
  learning_rate: 0.00012947776733736072
  policy_kwargs: {log_std_init: -0.8390265196735256, lstm_hidden_size: 32}
train: {total_timesteps: 250000}
eval: {validation_freq: 125000}
schedule: {enabled: true, bound: 1.7507385713282235}
