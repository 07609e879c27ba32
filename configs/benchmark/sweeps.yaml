# The entries of quick.yaml under one parameter at a time: degradation curves (`make sweeps`).
#   smc-gym benchmark configs/benchmark/sweeps.yaml --jobs 2
name: sweeps
description: >
  The contact and bilateral entries of quick.yaml (the analytic baselines and the shipped
  agents, each pooling the training seeds it ships) under one parameter at a time: mass scale
  and measurement delay on contact, wall stiffness and channel delay on bilateral, 100
  evaluation seeds per point, against the tuned SMC on the same seeds.
reference: smc
episodes: 100
entries:
  - baseline: smc-delay
  - baseline: pd
  - baseline: dob
  - baseline: smc-sponge
  - baseline: force-reflect
  - agent: contact_ppo
  - agent: contact_residual_ppo
  - agent: contact_residual_ppo_delay
  - agent: bilateral_ppo
  - agent: bilateral_residual_ppo
  - agent: bilateral_two_agent_shared_ppo
  - agent: bilateral_learned_master_smc_slave
# sweeps take the suites' 100 episodes per point: at 20 the intervals were wider and some
# verdicts changed (measured in docs/benchmark.md#what-it-costs)
sweeps:
  - {task: contact, scenario: randomized, field: mass_scale, values: [0.6, 0.8, 1.0, 1.2, 1.6, 2.0],
     train_range: [0.8, 1.2]}
  - {task: contact, scenario: randomized, field: delay_steps, values: [0, 1, 2, 3, 4],
     train_range: [0, 0]}
  - {task: bilateral, scenario: randomized, field: k_e, values: [200.0, 1000.0, 10000.0, 1.0e+5,
     1.0e+6, 3.0e+6], train_range: [500.0, 1.0e+6]}
  - {task: bilateral, scenario: randomized, field: delay_steps, values: [0, 1, 2, 4, 8],
     train_range: [0, 0]}
