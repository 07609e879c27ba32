# The piezo SMC's five gains tuned on the training distribution (randomized), the budget
# configs/tune/piezo_scheduled.yaml gives the gain-scheduled hybrid's PPO settings. Ranges: a
# factor 4 around the paper's C and D_F, D from a fifth of the paper's (at 1 kHz the paper's
# D T = 2.5) up, lam at most the one-step gain itself, eta_F over three decades around the
# paper's 0.25 mm/(s N). The constraints keep the SMC stable without hysteresis and on the
# stiffest cell: tuned on the hysteretic plant alone, whose small-signal gain after a reversal
# is about 0.6, the best gains limit-cycle on a linear stack (u_hf, the share of the command's
# power above 50 Hz, the Fig. 3 chattering criterion).
name: piezo_smc
task: piezo
scenario: randomized
controller: smc
space:
  C: {low: 200, high: 3200, log: true}
  D: {low: 100, high: 10000, log: true}
  lam: {low: 0.03, high: 1.0, log: true}
  D_F: {low: 475, high: 7600, log: true}
  eta_F: {low: 1.0e-6, high: 1.0e-3, log: true}
constraints:
  # the stiffest training cell under the largest force reference, with and without hysteresis:
  # where a fast force loop limit-cycles first
  - {scenario: randomized, env: {hysteresis: false, k_load: 5.0e+7, force_limit: 40.0},
     metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {k_load: 5.0e+7, force_limit: 40.0}, metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {hysteresis: false}, metric: u_hf, max: 0.1}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
