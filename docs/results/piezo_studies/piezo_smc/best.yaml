baseline: smc
task: piezo
label: piezo_smc (tuned, 600 cpu-s)
set:
- controller.C=2899.5063489820955
- controller.D=9675.709851328938
- controller.lam=0.12381024200202417
- controller.D_F=1240.025327874835
- controller.eta_F=0.00017853099205910293
