baseline: smc
task: piezo
label: piezo_smc (tuned, 600 cpu-s)
set:
- controller.C=2095.9378266946333
- controller.D=9703.684225898916
- controller.lam=0.11978541551600193
- controller.D_F=959.4363181148033
- controller.eta_F=0.0001560699749285434
