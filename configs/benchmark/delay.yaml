name: delay
description: 'Measurement delay (contact): the SMC, the SMC re-tuned on a 48-candidate
  grid (smc-delay), the SMC''s gains tuned by smc-gym tune with 600 CPU-s, and the
  gain-scheduled hybrid whose PPO settings got the same 600 CPU-s, ten training seeds (each run costs under 5 CPU-min),
  without and with an observation history in its search (the last 4 observations and actions,
  chosen by a second 600 CPU-s study) and with a recurrent policy (RecurrentPPO, chosen by a
  third); the residual hybrid trained with delay, ten seeds.'
episodes: 100
timeseries: false
rivals:
- smc-delay
- smc-tuned-delay
entries:
- baseline: smc-delay
- baseline: smc
  task: contact
  label: smc-tuned-delay
  set:
  - controller.C=215.3820256231306
  - controller.D=158.6102144837759
  - controller.lam=0.5663712456795947
- train: configs/train/contact_scheduled_ppo_delay_tuned.yaml
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  label: scheduled-ppo-tuned
- train: configs/train/contact_scheduled_ppo_delay_memory_tuned.yaml
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  label: scheduled-ppo-memory-tuned
- train: configs/train/contact_scheduled_recurrent_ppo_delay_tuned.yaml
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  label: scheduled-recurrent-ppo-tuned
- train: configs/train/contact_residual_ppo_delay.yaml
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  label: residual-ppo-delay
suites:
- task: contact
  scenario: randomized-delay
- task: contact
  scenario: randomized-delay
  name: delay-2
  env:
    delay_steps: 2
- task: contact
  scenario: heldout
