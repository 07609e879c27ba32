# Baselines and the shipped agents on the three tasks, no training: the README's results table
# (`make demo`). The degradation sweeps of the same entries are configs/benchmark/sweeps.yaml.
#   smc-gym benchmark configs/benchmark/quick.yaml --jobs 2
name: quick
description: >
  The analytic baselines and the agents shipped with smc-gym (trained with the configs in
  configs/train; each agent pools the training seeds it ships, 1-5 for most), on the three
  tasks, 100 evaluation seeds per suite, against the tuned SMC on the same seeds; on the piezo
  task the paper's SMC and the inverse-hysteresis baselines (the PID and the SMC behind the
  inverse tuned with 600 CPU-s, as the reference SMC is) against the reference SMC.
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
  # the inverse-hysteresis PID with the gains its 600 CPU-s study chose (configs/tune/
  # piezo_pid.yaml), the piezo task's honest baseline; then the hand-set preset, whose choice
  # saw some held-out episodes of the task before its rebuild (docs/piezo.md)
  - baseline: pi-pid
    task: piezo
    label: pi-pid-tuned
    set:
      - controller.kp=0.01350742442529513
      - controller.ki=727.7331034741662
      - controller.kd=4.990795404569183e-07
      - controller.g_F=0.6658893995990518
  - baseline: pi-pid
  - baseline: smc-invhyst
  - agent: contact_ppo
  - agent: contact_residual_ppo
  - agent: contact_residual_ppo_delay
  - agent: bilateral_ppo
  - agent: bilateral_residual_ppo
  - agent: bilateral_two_agent_shared_ppo
  - agent: bilateral_learned_master_smc_slave
suites:
  - {task: contact, scenario: nominal}
  - {task: contact, scenario: randomized}
  - {task: contact, scenario: randomized-delay}
  - {task: contact, scenario: heldout}
  - {task: bilateral, scenario: sponge}
  - {task: bilateral, scenario: steel}
  - {task: bilateral, scenario: randomized}
  - {task: bilateral, scenario: heldout}
  - {task: piezo, scenario: nominal}
  - {task: piezo, scenario: randomized}
  - {task: piezo, scenario: heldout}
timeseries: true
