# The SMC behind the nominal inverse hysteresis (smc-invhyst) with its five gains tuned on the
# training distribution (randomized): the box, budget, validation and stability constraints of
# piezo_smc.yaml, so the two SMCs differ only by the inverse in front of the stack. Behind the
# inverse the small-signal gain is about 1 (0.6 without it), so the same lam is a larger share
# of the loop; the box is the same for both.
name: piezo_invsmc
task: piezo
scenario: randomized
controller: smc-invhyst
space:
  C: {low: 200, high: 3200, log: true}
  D: {low: 100, high: 10000, log: true}
  lam: {low: 0.03, high: 1.0, log: true}
  D_F: {low: 475, high: 7600, log: true}
  eta_F: {low: 1.0e-6, high: 1.0e-3, log: true}
constraints:
  - {scenario: randomized, env: {hysteresis: false, k_load: 5.0e+7, force_limit: 40.0},
     metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {k_load: 5.0e+7, force_limit: 40.0}, metric: u_hf, max: 0.1}
  - {scenario: randomized, env: {hysteresis: false}, metric: u_hf, max: 0.1}
budget: {cpu_seconds: 600}
validation: {episodes: 32, rungs: 4}
seed: 0
