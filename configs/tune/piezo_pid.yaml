# The inverse-hysteresis PID's gains (pi-pid: position PID behind the nominal inverse
# hysteresis, force-limit loop) tuned on the training distribution (randomized), with the budget
# and validation of piezo_smc.yaml and piezo_scheduled.yaml. kp and ki T are shares of the
# position error corrected per step, g_F of the force error; kd in seconds. The ranges span the
# hand-set preset (kp 0.2, ki 300 /s, kd 0, g_F 0.3) by a factor 5 or more each way.
name: piezo_pid
task: piezo
scenario: randomized
controller: pi-pid
space:
  kp: {low: 0.01, high: 1.0, log: true}
  ki: {low: 30, high: 1000, log: true}
  kd: {low: 0.0, high: 3.0e-4}
  g_F: {low: 0.05, high: 1.0, log: true}
# the stability constraints of piezo_smc.yaml: every analytic entry tuned under the same rules
constraints:
  - {scenario: randomized, env: {hysteresis: false, k_load: 5.0e+7, force_limit: 40.0},
     metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {k_load: 5.0e+7, force_limit: 40.0}, metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {hysteresis: false}, metric: u_hf, max: 0.1}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
