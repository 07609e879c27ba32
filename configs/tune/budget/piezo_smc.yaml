# The budget axis on the piezo task (configs/benchmark/budget_piezo.yaml): the SMC's five gains,
# the box and stability constraints of configs/tune/piezo_smc.yaml. The benchmark sets the budget
# (its largest, in CPU-seconds) and reads the smaller ones off this study's first trials.
name: budget_piezo_smc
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
  - {scenario: randomized, env: {hysteresis: false, k_load: 5.0e+7, force_limit: 40.0},
     metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {k_load: 5.0e+7, force_limit: 40.0}, metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {hysteresis: false}, metric: u_hf, max: 0.1}
budget: {cpu_seconds: 1800}
validation: {episodes: 32, rungs: 4}
seed: 0
