# Pure TD3 on the piezo task's training distribution (randomized), the budget of pure PPO
# (piezo_ppo). Tuned by configs/tune/piezo_td3.yaml.
name: piezo_td3
task: piezo
scenario: randomized
algo: {name: td3}
train: {total_timesteps: 500000}
