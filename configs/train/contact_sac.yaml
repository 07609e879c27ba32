# Pure SAC on the contact task, nominal scenario.
# Measured (training seed 1, one torch thread, 2 cores): 1.0M env steps, 711 s wall, 703 CPU s.
# Did not learn: validation episodes failed throughout; on the evaluation seeds of nominal the
# best model costs 799.7 (SMC 0.384; the mass ends 0.8 m RMS from the reference), heldout 815
# (SMC 16.9) with 59/100 failures. These hyperparameters are not a working SAC baseline yet.
name: contact_sac
task: contact
scenario: nominal
algo:
  name: sac
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  policy_kwargs: {net_arch: [256, 256]}
train: {total_timesteps: 1000000, num_envs: 16, seed: 1, torch_threads: 1,
        checkpoint_freq: 250000}
normalize: {obs: true, reward: true}
eval: {validation_episodes: 16, validation_freq: 100000, final_episodes: 100,
       final_scenarios: [heldout]}
