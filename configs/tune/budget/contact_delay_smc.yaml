# The budget axis (configs/benchmark/budget_delay.yaml): the contact SMC's position-loop gains
# on the training distribution with measurement delay. The benchmark sets the budget (its
# largest, in CPU-seconds) and reads the smaller ones off this study's first trials.
name: budget_contact_delay_smc
task: contact
scenario: randomized-delay
controller: smc
space:
  C: {low: 30, high: 600, log: true}
  D: {low: 10, high: 1000, log: true}
  lam: {low: 0.05, high: 1.0, log: true}
budget: {cpu_seconds: 6000}
validation: {episodes: 32, rungs: 4}
seed: 0
