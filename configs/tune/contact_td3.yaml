# Pure TD3 on contact `nominal` with 600 CPU-s, the budget of the SMC studies and of the bilateral
# and piezo learner studies (pure PPO's contact study, contact_ppo.yaml, had 1200). Trials train
# 300k steps (the shipped 1M-step run cost 522 CPU-s) and are pruned at the validations of 100k
# and 200k; the exploration noise and the sub-envs (gradient steps per sample) are the settings
# the shipped run did not vary. Trials bound the failure step's reward (normalize.reward_floor),
# as contact_sac.yaml does.
name: contact_td3
task: contact
scenario: nominal
train: configs/train/contact_td3.yaml
set: ["train.total_timesteps=300000", "train.checkpoint_freq=0", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 3.0e-3, log: true}
  algo.action_noise_std: {low: 0.03, high: 0.5, log: true}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
budget: {cpu_seconds: 600}
validation: {episodes: 4}
seed: 0
