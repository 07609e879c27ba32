env: {}
set: []
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints: []
name: budget_bilateral_smc
task: bilateral
scenario: randomized
controller: smc
space:
  C_x:
    low: 10
    high: 90
    log: true
  D_x:
    low: 16.7
    high: 150
    log: true
  lam_x:
    low: 0.05
    high: 1.0
    log: true
  Q_m:
    low: 66.7
    high: 600
    log: true
  D_F:
    low: 16.7
    high: 150
    log: true
  lam_F:
    low: 0.05
    high: 1.0
    log: true
budget:
  cpu_seconds: 6000.0
