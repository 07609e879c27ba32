env: {}
set: []
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_contact_delay_smc
task: contact
scenario: randomized-delay
controller: smc
space:
  C:
    low: 30
    high: 600
    log: true
  D:
    low: 10
    high: 1000
    log: true
  lam:
    low: 0.05
    high: 1.0
    log: true
budget:
  cpu_seconds: 6000.0
