# The random search behind `smc-sponge` (docs/tuning_bilateral.md): the bilateral SMC re-tuned
# for the soft wall alone, the chance a learner trained on sponge gets. Log-uniform within a
# factor 3 of the shipped preset (2 for lam, at most the one-step gain of eq. 6).
#   smc-gym tune configs/tune/bilateral_smc_sponge.yaml
name: bilateral_smc_sponge
task: bilateral
scenario: sponge
controller: smc
sampler: random
space:
  C_x: {low: 10, high: 90, log: true}
  D_x: {low: 16.7, high: 150, log: true}
  lam_x: {low: 0.25, high: 1.0, log: true}
  Q_m: {low: 66.7, high: 600, log: true}
  D_F: {low: 16.7, high: 150, log: true}
  lam_F: {low: 0.25, high: 1.0, log: true}
budget: {cpu_seconds: 3600, trials: 400}
validation: {episodes: 16, rungs: 1}
seed: 0
