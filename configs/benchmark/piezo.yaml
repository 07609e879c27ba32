# The piezo task (paper Sec. 3.2's PZT experiment, docs/piezo.md): the paper's SMC, the shipped
# reference `smc`, the SMC's gains tuned by `smc-gym tune configs/tune/piezo_smc.yaml` with
# 600 CPU-s, the inverse-hysteresis baselines (pi-pid, smc-invhyst), and three learned entries
# trained here with ten training seeds each (a run costs under 5 CPU-min): pure PPO, residual PPO on `smc`, and the
# gain-scheduled hybrid whose PPO settings got the same 600 CPU-s
# (configs/tune/piezo_scheduled.yaml).
#   smc-gym benchmark configs/benchmark/piezo.yaml --jobs 1
name: piezo
description: >
  The PZT stack with hysteresis (Sec. 3.2, Figs. 4-5): the paper's SMC, the reference SMC, the
  SMC tuned with 600 CPU-s, inverse-hysteresis feed-forward with a PID or with the SMC, and
  pure, residual and tuned gain-scheduled PPO (its settings tuned with 600 CPU-s) with five
  training seeds each, on the nominal plant, the training distribution and the held-out set.
reference: smc
episodes: 100
timeseries: false
# every learned entry also head to head against the SMC's gains tuned with the learners' budget
rivals: [smc-tuned]
entries:
  - baseline: smc-paper
  - baseline: pi-pid
  - baseline: smc-invhyst
  - baseline: smc
    task: piezo
    label: smc-tuned
    set:
      - controller.C=2976.7894635123016
      - controller.D=9851.720896804942
      - controller.lam=0.112047117833446
      - controller.D_F=7388.742471956251
      - controller.eta_F=9.970266206889185e-07
  - train: configs/train/piezo_scheduled_ppo_tuned.yaml
    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    label: scheduled-ppo-tuned
  - train: configs/train/piezo_ppo.yaml
    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    label: ppo
  - train: configs/train/piezo_residual_ppo.yaml
    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
    label: residual-ppo
suites:
  - {task: piezo, scenario: nominal}
  - {task: piezo, scenario: randomized}
  - {task: piezo, scenario: heldout}
