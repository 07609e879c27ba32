# Outside policies against the SMC on the fixed evaluation seeds (docs/outside_policies.md).
# Run from this folder, so that `pid_policy` imports from the working directory:
#   cd examples && smc-gym benchmark outside_benchmark.yaml --jobs 2
# (policy files resolve from the working directory, else from this file's folder)
name: outside-example
description: >-
  A PPO policy trained by a CleanRL-style script in plain torch (cleanrl_ppo_contact.py,
  3M steps on contact/nominal, training seed 1), exported to ONNX and TorchScript with one
  sidecar, and a numpy PID behind the batched protocol, against the SMC.
episodes: 100
entries:
  - {policy: contact_cleanrl_ppo/policy.onnx, label: cleanrl-ppo (onnx)}
  - {policy: contact_cleanrl_ppo/policy.pt, label: cleanrl-ppo (torchscript)}
  - {policy: "pid_policy:make", task: contact, label: pid (module:callable)}
  - {baseline: pd}
suites:
  - {task: contact, scenario: nominal}
  - {task: contact, scenario: randomized}
  - {task: contact, scenario: heldout}
