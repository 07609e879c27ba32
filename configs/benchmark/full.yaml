# Every learned entry trained on demand from the shipped configs with five training seeds
# (reused where a finished run with the same resolved config exists in --runs-dir), the
# baselines, the four suites per task and one degradation sweep per parameter.
#   smc-gym benchmark configs/benchmark/full.yaml --jobs 2
name: full
description: >
  The learned entries trained from configs/train with training seeds 1 to 10 where a run costs at most 5 CPU-min
  (the residual hybrids), 1 to 5 otherwise (pooled as strata), the analytic baselines, four suites per task with 100 evaluation seeds each, and
  degradation curves in mass and gain scale, obstacle or wall stiffness, sensor noise and delay.
reference: smc
episodes: 100
entries:
  - baseline: smc-delay
  - baseline: pd
  - baseline: dob
  - baseline: force-reflect
  - {train: ../train/contact_ppo.yaml, seeds: [1, 2, 3, 4, 5]}
  - {train: ../train/contact_residual_ppo.yaml, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  - {train: ../train/contact_residual_ppo_delay.yaml, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  - {train: ../train/bilateral_ppo.yaml, seeds: [1, 2, 3, 4, 5]}
  - {train: ../train/bilateral_residual_ppo.yaml, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  - {train: ../train/bilateral_two_agent_shared_ppo.yaml, seeds: [1, 2, 3, 4, 5]}
suites:
  - {task: contact, scenario: nominal}
  - {task: contact, scenario: randomized}
  - {task: contact, scenario: randomized-delay}
  - {task: contact, scenario: heldout}
  - {task: bilateral, scenario: sponge}
  - {task: bilateral, scenario: steel}
  - {task: bilateral, scenario: randomized}
  - {task: bilateral, scenario: heldout}
sweeps:
  - {task: contact, scenario: randomized, field: mass_scale, values: [0.6, 0.8, 1.0, 1.2, 1.6, 2.0],
     train_range: [0.8, 1.2], episodes: 20}
  - {task: contact, scenario: randomized, field: gain_scale, values: [0.5, 0.8, 1.0, 1.2, 1.5],
     train_range: [0.8, 1.2], episodes: 20}
  - {task: contact, scenario: randomized, field: env_stiffness, values: [200.0, 500.0, 2000.0,
     5000.0, 20000.0], train_range: [500.0, 2000.0], episodes: 20}
  - {task: contact, scenario: randomized, field: noise_x, values: [0.0, 2.0e-5, 1.0e-4, 5.0e-4],
     train_range: [0.0, 2.0e-5], episodes: 20}
  - {task: contact, scenario: randomized, field: delay_steps, values: [0, 1, 2, 3, 4],
     train_range: [0, 0], episodes: 20}
  - {task: bilateral, scenario: randomized, field: mass_scale_s, values: [0.5, 0.8, 1.0, 1.2, 1.6],
     train_range: [0.8, 1.2], episodes: 20}
  - {task: bilateral, scenario: randomized, field: k_e, values: [200.0, 1000.0, 10000.0, 1.0e+5,
     1.0e+6, 3.0e+6], train_range: [500.0, 1.0e+6], episodes: 20}
  - {task: bilateral, scenario: randomized, field: noise_f, values: [0.0, 0.1, 0.3, 1.0],
     train_range: [0.0, 0.1], episodes: 20}
  - {task: bilateral, scenario: randomized, field: delay_steps, values: [0, 1, 2, 4, 8],
     train_range: [0, 0], episodes: 20}
timeseries: true
