env: {}
set: []
validation:
  episodes: 32
  rungs: 4
seed: 0
sampler: tpe
constraints:
- scenario: randomized
  env:
    hysteresis: false
    k_load: 50000000.0
    force_limit: 40.0
  metric: u_hf
  max: 0.1
- scenario: randomized
  env:
    k_load: 50000000.0
    force_limit: 40.0
  metric: u_hf
  max: 0.1
- scenario: randomized
  env:
    hysteresis: false
  metric: u_hf
  max: 0.1
name: budget_piezo_invsmc
task: piezo
scenario: randomized
controller: smc-invhyst
space:
  C:
    low: 200
    high: 3200
    log: true
  D:
    low: 100
    high: 10000
    log: true
  lam:
    low: 0.03
    high: 1.0
    log: true
  D_F:
    low: 475
    high: 7600
    log: true
  eta_F:
    low: 1.0e-06
    high: 0.001
    log: true
budget:
  cpu_seconds: 1800.0
