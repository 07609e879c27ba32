# Pure SAC on contact `nominal` with 600 CPU-s, the budget of the SMC studies and of the bilateral
# and piezo learner studies (pure PPO's contact study, contact_ppo.yaml, had 1200): the settings
# that decide whether an off-policy learner tracks at this budget. SAC had learned nothing by 300k
# steps from SB3's default entropy start and had a validation cost of 126.6 at 300k from a start
# of 0.01 (docs/training.md), so trials train 300k steps and are pruned at the validations of 100k
# and 200k. The number of sub-envs sets the gradient steps per sample (one per step of the vector
# env), the trade between CPU and sample efficiency; at 4 sub-envs one 100k-step stretch cost 405
# CPU-s, so 16 is the fewest. Trials bound the failure step's reward (normalize.reward_floor), as
# pure PPO's run with the floor does (configs/train/contact_ppo.yaml; the floor is on by default): without it the
# failures of the first random episodes set the reward scale for the rest of training.
name: contact_sac
task: contact
scenario: nominal
train: configs/train/contact_sac.yaml
set: ["train.total_timesteps=300000", "train.checkpoint_freq=0", "normalize.reward_floor=true"]
space:
  algo.learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
  algo.ent_coef: {choices: [auto_0.001, auto_0.01, auto_0.1]}
  algo.gamma: {choices: [0.98, 0.99, 0.995]}
  train.num_envs: {choices: [16, 32, 64]}
budget: {cpu_seconds: 600}
# nominal samples nothing: every validation episode is the same one
validation: {episodes: 4}
seed: 0
