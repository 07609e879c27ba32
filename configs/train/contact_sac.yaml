# Pure SAC on the contact task, nominal scenario.
# Measured results: docs/training.md#measured-results.
name: contact_sac
task: contact
scenario: nominal
algo:
  name: sac
  # SB3's own defaults (one gradient step per step of the vector env), written out in the
  # config this run records
  train_freq: 1
  gradient_steps: 1
  # a small initial entropy coefficient: from SB3's default start (1.0) the entropy bonus
  # dominated the normalised reward and the policy stayed random (docs/training.md)
  ent_coef: auto_0.01
train: {total_timesteps: 1000000}
