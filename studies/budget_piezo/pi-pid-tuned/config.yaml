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
name: budget_piezo_pid
task: piezo
scenario: randomized
controller: pi-pid
space:
  kp:
    low: 0.01
    high: 1.0
    log: true
  ki:
    low: 30
    high: 1000
    log: true
  kd:
    low: 0.0
    high: 0.0003
  g_F:
    low: 0.05
    high: 1.0
    log: true
budget:
  cpu_seconds: 1800.0
