# The 48-point grid behind `smc-delay` (docs/tuning.md): the position-loop gains only, the force
# loop as tuned, ranked on the training distribution with measurement delay, under the
# admissibility constraints of contact_smc.yaml. contact_smc_delay.yaml searches the same gains
# with TPE and the learner's budget instead.
#   smc-gym tune configs/tune/contact_smc_delay_grid.yaml
name: contact_smc_delay_grid
task: contact
scenario: randomized-delay
controller: smc
sampler: grid
set: [controller.eta=0.0, controller.contact_threshold=2.0, controller.eta_F=0.2,
      controller.D_F=3000.0, controller.sigma_cap=0.0]
space:
  C: {choices: [50.0, 100.0, 150.0, 250.0]}
  lam: {choices: [0.05, 0.1, 0.2, 0.3]}
  D: {choices: [30.0, 100.0, 300.0]}
constraints:
  - {scenario: paper-limit40, metric: track_rmse, max: 1.0e-3}
  - {scenario: paper-limit12, metric: track_rmse, max: 1.0e-3}
  - {scenario: nominal-limit12, metric: track_rmse, max: 1.0e-3}
  - {scenario: paper-limit40, metric: force_exceed_rms, max: 1.0}
  - {scenario: paper-limit12, metric: force_exceed_rms, max: 1.0}
  - {scenario: nominal-limit12, metric: force_exceed_rms, max: 1.0}
budget: {cpu_seconds: 3600}
validation: {episodes: 16}
seed: 0
