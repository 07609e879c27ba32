# contact_scheduled_ppo_delay with the PPO settings, bound and observation history that `smc-gym
# tune configs/tune/contact_scheduled_delay_memory.yaml` chose in 608 CPU-s (20 trials, 14
# complete; history 4: the last 4 observations and actions); docs/results/delay.md scores it
# with five training seeds.
name: contact_scheduled_ppo_delay_memory_tuned
task: contact
scenario: randomized-delay
algo:
  name: ppo
  learning_rate: 0.0002985323331256914
  policy_kwargs: {log_std_init: -1.5429126227141574}
train: {total_timesteps: 500000}
memory: {history: 4}
schedule: {enabled: true, bound: 1.8385131911477937}
