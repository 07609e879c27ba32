# contact_ppo.yaml without the reward floor (normalize.reward_floor, on by default): the
# ablation of docs/training.md#the-reward-floor. Everything else, the 6M steps included, is
# contact_ppo.yaml's, so the two differ in the floor alone.
name: contact_ppo_no_floor
task: contact
scenario: nominal
algo: {name: ppo}
train: {total_timesteps: 6000000}
normalize: {reward_floor: false}
