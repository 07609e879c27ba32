# Master and slave as two agents with one shared policy (agent indicator in the observation),
# sponge.
# Each agent trains on its own reward (r_master, r_slave; w_shared 0.5). Steps count agent
# steps, two per simulated step: 12M agent steps are 6M simulated steps, the budget of
# bilateral_ppo.yaml, and the checkpoint and validation spacing are those of bilateral_ppo.yaml
# in simulated steps. A batch of 4096 rows gives the same number of gradient steps per rollout
# as the single agent's 2048. Measured results: docs/training.md#two-agents.
name: bilateral_two_agent_shared_ppo
task: bilateral
scenario: sponge
algo: {name: ppo, batch_size: 4096}
train: {total_timesteps: 12000000, checkpoint_freq: 1000000}
team: {mode: shared}
eval: {validation_freq: 500000, final_scenarios: [steel, randomized, heldout]}
