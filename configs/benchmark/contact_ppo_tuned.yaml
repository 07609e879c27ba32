# Pure PPO on contact `nominal` against the SMC: the tuned settings (configs/tune/contact_ppo.yaml,
# 1200 CPU-s) trained for 10 CPU-minutes, with its learning curve.
#   smc-gym benchmark configs/benchmark/contact_ppo_tuned.yaml --jobs 1
name: contact_ppo_tuned
description: >
  Pure PPO on contact nominal, settings tuned by smc-gym tune (1200 CPU-s of 2M-step trials),
  trained for the target's budget of 10 CPU-minutes, against the SMC on the same seeds.
episodes: 100
timeseries: true
entries:
  - {train: ../train/contact_ppo_tuned.yaml, seeds: [1], label: ppo-tuned}
suites:
  - {task: contact, scenario: nominal}
  - {task: contact, scenario: heldout}
