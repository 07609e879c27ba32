# A mixed team: a learned master with the SMC's slave half (team.fixed: smc, the default),
# sponge. The master trains on its own reward (r_master, w_shared 0.5); 6M simulated steps, the
# budget of bilateral_ppo.yaml. Measured results: docs/training.md#two-agents.
name: bilateral_learned_master_smc_slave
task: bilateral
scenario: sponge
algo: {name: ppo}
train: {total_timesteps: 6000000}
team: {mode: master}
eval: {final_scenarios: [steel, randomized, heldout]}
