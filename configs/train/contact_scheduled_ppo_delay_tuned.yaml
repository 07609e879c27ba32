# contact_scheduled_ppo_delay with the PPO settings and bound that `smc-gym tune
# configs/tune/contact_scheduled_delay.yaml` chose in 600 CPU-s (runs/tune/.../best.yaml);
# docs/results/delay.md scores it with five training seeds.
name: contact_scheduled_ppo_delay_tuned
task: contact
scenario: randomized-delay
algo:
  name: ppo
  learning_rate: 0.0008946920030388469
  policy_kwargs: {log_std_init: -1.4266609672699813}
train: {total_timesteps: 500000}
schedule: {enabled: true, bound: 3.9191419268495977}
