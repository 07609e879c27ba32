# The entries of quick.yaml under one parameter at a time: degradation curves (`make sweeps`).
#   smc-gym benchmark configs/benchmark/sweeps.yaml --jobs 2
name: sweeps
description: >
  The analytic baselines and the agents shipped with smc-gym (trained with the configs in
  configs/train; each agent pools the training seeds it ships, 1-5 for most), on the three tasks, 100 evaluation seeds per suite, against
  the tuned SMC on the same seeds; on the piezo task the paper's SMC, the SMC tuned with
  600 CPU-s and the inverse-hysteresis baselines against the reference SMC.
reference: smc
episodes: 100
entries:
  - baseline: smc-delay
  - baseline: pd
  - baseline: dob
  - baseline: smc-sponge
  - baseline: force-reflect
  - baseline: smc-paper
    task: piezo
  - baseline: smc
    task: piezo
    label: smc-tuned
    set:
      - controller.C=2976.7894635123016
      - controller.D=9851.720896804942
      - controller.lam=0.112047117833446
      - controller.D_F=7388.742471956251
      - controller.eta_F=9.970266206889185e-07
  - baseline: pi-pid
  - baseline: smc-invhyst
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
