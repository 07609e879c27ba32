# The piezo SMC's five gains tuned on the training distribution (randomized), the budget
# configs/tune/piezo_scheduled.yaml gives the gain-scheduled hybrid's PPO settings. Ranges: a
# factor 4 around the shipped `smc` (the paper's C, D, D_F, eta_F at lam = 0.3 of eq. 6's one-step
# gain), lam at most the one-step gain itself.
name: piezo_smc
task: piezo
scenario: randomized
controller: smc
space:
  C: {low: 200, high: 3200, log: true}
  D: {low: 625, high: 10000, log: true}
  lam: {low: 0.05, high: 1.0, log: true}
  D_F: {low: 475, high: 7600, log: true}
  eta_F: {low: 6.25e-8, high: 1.0e-6, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
