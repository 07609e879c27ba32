# Pure PPO on contact `nominal` against the SMC, with the reward floor (contact_ppo.yaml; the
# floor is on by default), five training seeds, and its learning curve. The same config without
# the floor (contact_ppo_no_floor.yaml) is the ablation; the shipped contact_ppo and the rows of
# configs/benchmark/full.yaml were trained without it.
#   smc-gym benchmark configs/benchmark/contact_ppo.yaml --jobs 1
name: contact_ppo
description: >
  Pure PPO on contact nominal with the reward floor (contact_ppo.yaml's settings and 6M steps),
  five training seeds, against the SMC on the same seeds.
episodes: 100
timeseries: true
entries:
  - {train: ../train/contact_ppo.yaml, seeds: [1, 2, 3, 4, 5], label: ppo-floor}
suites:
  - {task: contact, scenario: nominal}
  - {task: contact, scenario: randomized}
  - {task: contact, scenario: heldout}
