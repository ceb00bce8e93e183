# generalist_state_body_broad_plus with the actor's and critic's layers in bfloat16
# (`ppo.network.bf16`: torch.autocast; weights, optimizer and log-probabilities stay float32).
# `agileflight bench train` runs the loop at 1.2x float32's env-steps/s in bfloat16 on the
# project's 2-core CPU (docs/benchmarks.md); this run asks whether it learns as well. One change
# against generalist_state_body_broad_plus's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_bf16.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_bf16
total_env_steps: 50000000
ppo:
  network:
    bf16: true
