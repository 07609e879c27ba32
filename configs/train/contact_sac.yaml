# Pure SAC on the contact task, nominal scenario.
# Measured (training seed 1, one torch thread, 2 cores): 1.0M env steps, 860 s wall, 761 CPU s.
# Evaluation seeds 1000000-1000099 of nominal: cost 25.74 (SMC 0.384), track_rmse 25.7 mm
# (SMC 0.38 mm), better than the SMC on 0/100; heldout 843.5 (SMC 16.9), 82/100 failures.
# What mattered: the initial entropy coefficient. SB3's default (auto, starting at 1.0) kept
# the policy random against the normalised reward and every validation episode failed (best
# cost 799.7 after 1M steps); starting at 0.01 (ent_coef: auto_0.01) it learned: 126.6 at 300k
# steps, 40.3 at 512k. gSDE (use_sde, log_std_init -2) with the same start did worse in a 300k
# probe (619). Still far from PPO (2.48 at 6M steps, 176 CPU s).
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
  ent_coef: auto_0.01
  policy_kwargs: {net_arch: [256, 256]}
train: {total_timesteps: 1000000, num_envs: 16, seed: 1, torch_threads: 1,
        checkpoint_freq: 250000}
normalize: {obs: true, reward: true}
eval: {validation_episodes: 16, validation_freq: 100000, final_episodes: 100,
       final_scenarios: [heldout]}
