# piezo_scheduled_ppo with the PPO settings and bound that `smc-gym tune
# configs/tune/piezo_scheduled.yaml` chose in 619 CPU-s on randomized (runs/tune/piezo_scheduled/
# best.yaml); configs/benchmark/piezo.yaml scores it with five training seeds (docs/piezo.md).
name: piezo_scheduled_ppo_tuned
task: piezo
scenario: randomized
algo:
  name: ppo
  learning_rate: 0.0005186992462918066
  policy_kwargs: {log_std_init: -0.7912727671641011}
train: {total_timesteps: 500000}
schedule: {enabled: true, bound: 3.8026780678571943}
