# The contact SMC's position-loop gains re-tuned for measurement delay, on the training
# distribution with delay; the same budget as configs/tune/contact_scheduled_delay.yaml gives
# the learner.
name: contact_smc_delay
task: contact
scenario: randomized-delay
controller: smc
space:
  C: {low: 30, high: 600, log: true}
  D: {low: 10, high: 1000, log: true}
  lam: {low: 0.05, high: 1.0, log: true}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
