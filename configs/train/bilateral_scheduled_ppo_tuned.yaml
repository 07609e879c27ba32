# bilateral_scheduled_ppo with the PPO settings and bound that `smc-gym tune
# configs/tune/bilateral_scheduled.yaml` chose in 613 CPU-s (26 trials);
# configs/benchmark/bilateral_tuned.yaml scores it with five training seeds.
name: bilateral_scheduled_ppo_tuned
task: bilateral
scenario: randomized
algo:
  name: ppo
  learning_rate: 8.625916215436731e-05
  policy_kwargs:
    log_std_init: -0.43075744156011847
train:
  total_timesteps: 500000
schedule:
  enabled: true
  bound: 2.461992820754448
eval:
  final_scenarios:
  - sponge
  - steel
  - heldout
