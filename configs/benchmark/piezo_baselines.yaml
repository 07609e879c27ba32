# The piezo task's analytic entries alone, no training: the paper's SMC, the inverse-hysteresis
# baselines (the PID hand-set and tuned with 600 CPU-s, configs/tune/piezo_pid.yaml; the SMC
# behind the inverse, its gains from configs/tune/piezo_invsmc.yaml), against the reference SMC
# (itself the choice of configs/tune/piezo_smc.yaml's 600 CPU-s). configs/benchmark/piezo.yaml
# adds the learned entries.
#   smc-gym benchmark configs/benchmark/piezo_baselines.yaml
name: piezo_baselines
description: >
  The PZT stack with hysteresis (Sec. 3.2, Figs. 4-5), analytic entries only: the paper's SMC
  and inverse-hysteresis feed-forward with a PID (hand-set and tuned) or with the SMC, against
  the reference SMC tuned with 600 CPU-s, on the nominal plant, the training distribution and
  the held-out set.
reference: smc
episodes: 100
timeseries: false
entries:
  - baseline: smc-paper
  - baseline: pi-pid
  - baseline: pi-pid
    task: piezo
    label: pi-pid-tuned
    set:  # configs/tune/piezo_pid.yaml, 600 CPU-s (docs/results/piezo_studies/piezo_pid)
      - controller.kp=0.01350742442529513
      - controller.ki=727.7331034741662
      - controller.kd=4.990795404569183e-07
      - controller.g_F=0.6658893995990518
  - baseline: smc-invhyst
suites:
  - {task: piezo, scenario: nominal}
  - {task: piezo, scenario: randomized}
  - {task: piezo, scenario: heldout}
