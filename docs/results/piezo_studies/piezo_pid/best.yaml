baseline: pi-pid
task: piezo
label: piezo_pid (tuned, 601 cpu-s)
set:
- controller.kp=0.01350742442529513
- controller.ki=727.7331034741662
- controller.kd=4.990795404569183e-07
- controller.g_F=0.6658893995990518
