# Both sides tuned with the same budget on the bilateral training distribution.
#   smc-gym benchmark configs/benchmark/bilateral_tuned.yaml --jobs 1
name: bilateral_tuned
description: 'Bilateral, both sides tuned with the same budget on randomized: the SMC''s six gains
  tuned by smc-gym tune (600 CPU-s), and the gain-scheduled hybrid whose PPO settings got the same
  budget, five training seeds; the SMC re-tuned for sponge alone (smc-sponge).'
episodes: 100
timeseries: false
entries:
- baseline: smc-sponge
- baseline: smc
  task: bilateral
  label: smc-tuned-randomized
  set:
  - controller.C_x=61.452687619272965
  - controller.D_x=117.9500724567481
  - controller.lam_x=0.2504190993464258
  - controller.Q_m=160.62585296649033
  - controller.D_F=91.07951982077718
  - controller.lam_F=0.3370773311098219
- train: configs/train/bilateral_scheduled_ppo_tuned.yaml
  seeds:
  - 1
  - 2
  - 3
  - 4
  - 5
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
