# Pure SAC on the piezo task's training distribution (randomized), the budget of pure PPO
# (piezo_ppo). The algorithm block is contact_sac's: SB3's one gradient step per step of the
# vector env, and a small initial entropy coefficient (from SB3's start of 1.0 the entropy bonus
# dominated the normalised reward on contact). Tuned by configs/tune/piezo_sac.yaml.
name: piezo_sac
task: piezo
scenario: randomized
algo:
  name: sac
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.01
train: {total_timesteps: 500000}
