# The paper's figures and claims, each one row of a table: claim, where, measured, holds.
#   smc-gym benchmark configs/benchmark/paper.yaml
name: paper
description: >
  Sec. 3.2 Fig. 3 (contact: compliance alpha = 0.25, force limits F0 = 40 and 12 N), Sec. 3.2
  Fig. 5 (the PZT stack experiment: x_r = 20 + cos(0.5 t) um, force references 11.5 and
  21.5 N, the transitions between position and force tracking), Sec. 3.4
  Fig. 7 (bilateral: soft and hard environment), Sec. 2.3 (boundary layer of the discrete-time
  SMC against the relay, against the sample time T) and Sec. 2.4 (error dynamics with
  Psi = D sigma), plus the SMC against the paper's own constants and the relay on the paper's
  scenarios, and on the piezo task the inverse-hysteresis baselines (pi-pid, smc-invhyst).
reference: smc
episodes: 10
entries:
  - baseline: smc-paper
  - baseline: relay
  - baseline: pi-pid
  - baseline: smc-invhyst
suites:
  - {task: contact, scenario: paper}
  - {task: contact, scenario: paper-limit40}
  - {task: contact, scenario: paper-limit12}
  - {task: bilateral, scenario: sponge}
  - {task: bilateral, scenario: steel}
  - {task: piezo, scenario: paper}
  - {task: piezo, scenario: paper-limit21.5}
claims: [fig3, fig5, fig7, sec2.3, sec2.4]
timeseries: false
