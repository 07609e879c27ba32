# The answer across budgets (docs/budgets.md) on the piezo task (docs/piezo.md): the SMC's
# gains, the SMC behind the nominal inverse hysteresis, the inverse-hysteresis PID, and the
# settings and trial length of the gain-scheduled hybrid, the residual hybrid, pure PPO, SAC and
# TD3, each tuned with 10 and 30 CPU-minutes on randomized, one study per side run one trial at
# a time; each learner's choice at a budget trained again on training seeds 1-5 and met by the
# SMC, the inverse-hysteresis SMC and the inverse-hysteresis PID tuned with the same budget.
#   smc-gym benchmark configs/benchmark/budget_piezo.yaml --jobs 1
# (--jobs 1: the sides run back to back on one core, so their CPU-seconds compare)
name: budget_piezo
description: >
  The PZT stack with hysteresis across two budgets: the SMC's gains, the SMC behind the
  inverse hysteresis and the inverse-hysteresis PID, and the gain-scheduled hybrid, the
  residual hybrid, pure PPO, SAC and TD3 with their settings and trial length, each tuned with
  10 and 30 CPU-minutes on randomized; every learner's choice trained on five training seeds and
  scored against the SMC, the inverse-hysteresis SMC and the inverse-hysteresis PID tuned with
  its budget.
episodes: 100
timeseries: false
entries: []
budgets:
  cpu_minutes: [10, 30]
  seeds: [1, 2, 3, 4, 5]
  # each learner meets the three controllers tuned with its budget; the SMC leads
  rival: [smc-tuned, smc-invhyst-tuned, pi-pid-tuned]
  sides:
    - {label: smc-tuned, tune: ../tune/budget/piezo_smc.yaml}
    - {label: smc-invhyst-tuned, tune: ../tune/budget/piezo_invsmc.yaml}
    - {label: pi-pid-tuned, tune: ../tune/budget/piezo_pid.yaml}
    - {label: scheduled, tune: ../tune/budget/piezo_scheduled.yaml}
    - {label: residual, tune: ../tune/budget/piezo_residual.yaml}
    - {label: ppo, tune: ../tune/budget/piezo_ppo.yaml}
    - {label: sac, tune: ../tune/budget/piezo_sac.yaml}
    - {label: td3, tune: ../tune/budget/piezo_td3.yaml}
suites:
  - {task: piezo, scenario: randomized}
  - {task: piezo, scenario: heldout}
