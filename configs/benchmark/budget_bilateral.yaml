# The answer across budgets (docs/budgets.md), bilateral: the SMC's six gains and each
# learner's settings and trial length tuned with 10, 30 and 100 CPU-minutes, one study per side
# run one trial at a time; each learner's choice trained again on training seeds 1-5 and met by
# the SMC tuned with the same budget.
#   smc-gym benchmark configs/benchmark/budget_bilateral.yaml --jobs 1
name: budget_bilateral
description: >
  Bilateral across budgets: the SMC's gains and the settings and trial length of the
  gain-scheduled hybrid, the residual hybrid and pure PPO, each tuned with 10, 30 and 100
  CPU-minutes on randomized; every learner's choice trained on five training seeds and scored
  against the SMC tuned with its budget.
episodes: 100
timeseries: false
entries: []
budgets:
  cpu_minutes: [10, 30, 100]
  seeds: [1, 2, 3, 4, 5]
  rival: smc-tuned
  sides:
    - {label: smc-tuned, tune: ../tune/budget/bilateral_smc.yaml}
    - {label: scheduled, tune: ../tune/budget/bilateral_scheduled.yaml}
    - {label: residual, tune: ../tune/budget/bilateral_residual.yaml}
    - {label: ppo, tune: ../tune/budget/bilateral_ppo.yaml}
suites:
  - {task: bilateral, scenario: randomized}
  - {task: bilateral, scenario: heldout}
