# Pure PPO on contact `nominal`: the settings that decide whether a memoryless or a short-memory
# policy can track to the SMC's precision. Trials train 2M steps; the chosen settings are then
# trained with five seeds within 10 CPU-minutes each (docs/training.md).
name: contact_ppo
task: contact
scenario: nominal
train: configs/train/contact_ppo.yaml
set: ["train.total_timesteps=2000000"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
  algo.policy_kwargs.log_std_init: {low: -3.0, high: -0.5}
  algo.gamma: {choices: [0.99, 0.995, 0.999]}
  algo.n_epochs: {choices: [5, 10]}
  memory.history: {choices: [0, 2, 4]}
budget: {cpu_seconds: 1200}
# nominal samples nothing: every validation episode is the same one
validation: {episodes: 4}
seed: 0
