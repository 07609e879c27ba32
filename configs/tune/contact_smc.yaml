# The search behind the contact task's tuned `smc` preset (docs/tuning.md): a grid over the
# position and force loops, ranked on the training distribution. A candidate is admissible only
# if it meets half the README's targets (tracking RMSE 1 mm, force-limit exceedance RMS 1 N) on
# the deterministic force-limit scenarios and never fails.
#   smc-gym tune configs/tune/contact_smc.yaml
name: contact_smc
task: contact
scenario: randomized
controller: smc
sampler: grid
set: [controller.eta=0.0, controller.contact_threshold=2.0]
space:
  C: {choices: [100.0, 150.0, 250.0]}
  lam: {choices: [0.2, 0.3, 0.5]}
  D: {choices: [100.0, 300.0, 1000.0]}
  eta_F: {choices: [0.2, 0.5, 1.0]}
  D_F: {choices: [300.0, 1000.0, 3000.0]}
  sigma_cap: {choices: [0.0, 0.5]}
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
