# The budget axis on the piezo task (configs/benchmark/budget_piezo.yaml): the inverse-hysteresis
# PID's four gains, the box and constraints of configs/tune/piezo_pid.yaml. The benchmark sets the
# budget (its largest, in CPU-seconds) and reads the smaller ones off this study's first trials.
name: budget_piezo_pid
task: piezo
scenario: randomized
controller: pi-pid
space:
  kp: {low: 0.01, high: 1.0, log: true}
  ki: {low: 30, high: 1000, log: true}
  kd: {low: 0.0, high: 3.0e-4}
  g_F: {low: 0.05, high: 1.0, log: true}
constraints:
  - {scenario: randomized, env: {hysteresis: false, k_load: 5.0e+7, force_limit: 40.0},
     metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {k_load: 5.0e+7, force_limit: 40.0}, metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {hysteresis: false}, metric: u_hf, max: 0.1}
budget: {cpu_seconds: 1800}
validation: {episodes: 32, rungs: 4}
seed: 0
