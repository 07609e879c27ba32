# Master and slave as two agents against one policy on both actuators and the SMC, all on the
# same budget (6M simulated steps) and the same evaluation seeds.
#   smc-gym benchmark configs/benchmark/two_agent.yaml --jobs 2
name: two_agent
description: >
  The shipped two-agent runs (shared policy, independent policies with the settings tuned
  with 600 CPU-s and the reward floor, a learned slave with the SMC
  master, a learned master with the SMC slave) and single-agent PPO on both actuators, each
  trained for 6M simulated steps on sponge (each pooling the training seeds it ships), and the SMC re-tuned for sponge
  (smc-sponge, training seeds), scored against the bilateral SMC
  on 100 evaluation seeds of sponge, steel and randomized.
reference: smc
episodes: 100
entries:
  - baseline: smc-sponge
  - {agent: bilateral_two_agent_shared_ppo, label: shared}
  - {agent: bilateral_two_agent_independent_ppo_tuned, label: "independent, tuned, reward floor"}
  - {agent: bilateral_learned_slave_smc_master, label: learned slave + SMC master}
  - {agent: bilateral_learned_master_smc_slave, label: learned master + SMC slave}
  - {agent: bilateral_ppo, label: single-agent PPO}
suites:
  - {task: bilateral, scenario: sponge}
  - {task: bilateral, scenario: steel}
  - {task: bilateral, scenario: randomized}
timeseries: true
# every learned entry also head to head against the SMC re-tuned for sponge
rivals: [smc-sponge]
