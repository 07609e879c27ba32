# The bilateral SMC's six gains tuned on the training distribution (randomized), the same
# budget configs/tune/bilateral_scheduled.yaml gives the gain-scheduled hybrid's PPO settings.
# The ranges are those of the random search behind smc-sponge (bilateral_smc_sponge.yaml):
# a factor 3 around the shipped preset, lam at most the one-step gain of eq. 6. lam reaches down to
# 0.05: with 0.25 as the lower bound the first study's best lam_x was 0.255, at the edge
# (docs/tuning_bilateral.md).
name: bilateral_smc
task: bilateral
scenario: randomized
controller: smc
space:
  C_x: {low: 10, high: 90, log: true}
  D_x: {low: 16.7, high: 150, log: true}
  lam_x: {low: 0.05, high: 1.0, log: true}
  Q_m: {low: 66.7, high: 600, log: true}
  D_F: {low: 16.7, high: 150, log: true}
  lam_F: {low: 0.05, high: 1.0, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
