# contact_ppo.yaml with the reward floor: each reward bounded below at -step_cost_max / (1 - gamma)
# before normalisation, so that the failures of the first random episodes do not set the reward
# scale for the rest of training (docs/training.md#the-reward-floor). Everything else, the 6M
# steps included, is contact_ppo.yaml's, so the two differ in the floor alone.
name: contact_ppo_floor
task: contact
scenario: nominal
algo: {name: ppo}
train: {total_timesteps: 6000000}
normalize: {reward_floor: true}
