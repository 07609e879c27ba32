# A mixed team: a learned slave with the SMC's master half (team.fixed: smc, the default),
# sponge. The slave trains on its own reward (r_slave, w_shared 0.5); 6M simulated steps, the
# budget of bilateral_ppo.yaml. Measured results: docs/training.md#two-agents.
name: bilateral_learned_slave_smc_master
task: bilateral
scenario: sponge
algo: {name: ppo}
train: {total_timesteps: 6000000}
team: {mode: slave}
eval: {final_scenarios: [steel, randomized, heldout]}
