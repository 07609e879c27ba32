baseline: smc-invhyst
task: piezo
label: piezo_invsmc (tuned, 603 cpu-s)
set:
- controller.C=2297.698146921005
- controller.D=9266.891151365144
- controller.lam=0.10468781375825927
- controller.D_F=4117.188225096058
- controller.eta_F=9.503133086263245e-05
