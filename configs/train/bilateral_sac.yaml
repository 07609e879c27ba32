# Pure SAC on the bilateral task, sponge environment. ent_coef stays SB3's default: the small
# start that made contact_sac.yaml learn made this run worse (docs/training.md).
# Measured results: docs/training.md#measured-results.
name: bilateral_sac
task: bilateral
scenario: sponge
algo:
  name: sac
  # SB3's own defaults (one gradient step per step of the vector env), written out in the
  # config this run records
  train_freq: 1
  gradient_steps: 1
train: {total_timesteps: 1000000}
eval: {final_scenarios: [steel, heldout]}
