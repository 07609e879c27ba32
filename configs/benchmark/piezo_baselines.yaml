# The piezo task's analytic entries alone, no training: the paper's SMC, the SMC tuned with
# 600 CPU-s (configs/tune/piezo_smc.yaml), the inverse-hysteresis baselines (the PID hand-set
# and tuned with 600 CPU-s, configs/tune/piezo_pid.yaml), against the
# reference SMC. configs/benchmark/piezo.yaml adds the learned entries.
#   smc-gym benchmark configs/benchmark/piezo_baselines.yaml
name: piezo_baselines
description: >
  The PZT stack with hysteresis (Sec. 3.2, Figs. 4-5), analytic entries only: the paper's SMC,
  the SMC tuned with 600 CPU-s, inverse-hysteresis feed-forward with a PID or with the SMC,
  against the reference SMC, on the nominal plant, the training distribution and the held-out
  set.
reference: smc
episodes: 100
timeseries: false
entries:
  - baseline: smc-paper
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
  - baseline: pi-pid
    task: piezo
    label: pi-pid-tuned
    set:
      - controller.kp=0.01742705664829297
      - controller.ki=274.0771018686727
      - controller.kd=7.95627313827474e-06
      - controller.g_F=0.9936312397712249
  - baseline: smc-invhyst
suites:
  - {task: piezo, scenario: nominal}
  - {task: piezo, scenario: randomized}
  - {task: piezo, scenario: heldout}
