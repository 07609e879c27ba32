# Both sides tuned with the same budget on the bilateral training distribution.
#   smc-gym benchmark configs/benchmark/bilateral_tuned.yaml --jobs 1
name: bilateral_tuned
description: 'Bilateral, both sides tuned with the same budget on randomized: the SMC''s six gains
  tuned by smc-gym tune (600 CPU-s), and the gain-scheduled hybrid whose PPO settings got the same
  budget, ten training seeds (a run costs under 5 CPU-min); the SMC re-tuned for sponge alone (smc-sponge).'
episodes: 100
timeseries: false
rivals:
- smc-tuned-randomized
- smc-sponge
entries:
- baseline: smc-sponge
- baseline: smc
  task: bilateral
  label: smc-tuned-randomized
  set:
  - controller.C_x=63.67062809845528
  - controller.D_x=72.23375971098132
  - controller.lam_x=0.33800632146817833
  - controller.Q_m=310.87481758419773
  - controller.D_F=110.1265061235392
  - controller.lam_F=0.4526104043452378
- train: configs/train/bilateral_scheduled_ppo_tuned.yaml
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  label: scheduled-ppo-tuned
suites:
- task: bilateral
  scenario: sponge
- task: bilateral
  scenario: steel
- task: bilateral
  scenario: randomized
- task: bilateral
  scenario: heldout
