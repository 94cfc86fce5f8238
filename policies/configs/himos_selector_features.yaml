# HIMOS selector with per-slot instance features, warm-started from SGoLAM+ (ours):
# `himos train selector --config policies/configs/himos_selector_features.yaml`
# As himos_selector_warm_sgolam.yaml (SGoLAM+ teacher, 12 fit epochs) with one change: the
# observation has each instance slot's kind and distance (`env.instance_features`, ours). The
# paper's policy reads both from the slot colours on its map; ours, a small CNN trained for
# tens of thousands of decisions, did not learn to, and so could not prefer the nearest
# target as SGoLAM+ does (the SPL gap, docs/results.md). Two more keys (ours) keep the fit
# from stalling, which it did with the features (cross-entropy 1.02 -> 1.00, 54 % agreement:
# the critic's tanh layers saturated within 100 steps and its error swamped the shared
# layers): the critic starts at the mean return, and actor and critic have one extractor each.
# And the learner is shown the mask SGoLAM+ chose among: shown the env's, it saw SGoLAM+
# explore locally beside valid doors it knew had no path (605 of its 804 local explorations)
# and learned to explore locally beside reachable ones (seen: 89.6 % / 36.8).
# As policies/configs/himos_selector.yaml (the paper's setup, CPU departures marked there),
# plus a warm start (ours): the policy first imitates Greedy's decisions, the critic fits the
# returns that followed, then PPO fine-tunes on the task's reward. PPO from random weights did
# not improve in 22k decisions on this CPU (docs/learning.md), where the paper trains for
# millions on GPUs. `imitation: {decisions: 0}` is the paper's from-scratch training.
env:
  split: seen            # train on the seen apartments (Sec. V-A)
  mode: train            # teleporting navigation along waypoints, magic opening (Sec. IV-D)
  map_size: 84           # ours: 224 in the paper; 84 keeps the small CNN at ~800 samples/s
  frontier_strategy: nearest
  local_policy: himos_skills.skills.policies.reactive_explorer:ReactiveExplorer  # frozen (docs/learning.md)
  instance_features: true  # ours: per-slot kind (target, container, door) and distance in the observation
ablation:
  masking: true          # invalid action masking (Sec. IV-C)
  no_frontier: false
  no_local: false
imitation:
  teacher: sgolam        # the SGoLAM+ baseline (Sec. V-B), as trees/sgolam.yaml
  teacher_config: {door_radius: 2.5, retries: 2}
  decisions: 6000        # ~130 training episodes, two workers
  epochs: 12
  learning_rate: 0.0003
  value_bias_from_returns: true  # ours: the critic starts at the mean return, not 0 (docs/learning.md)
  teacher_mask: true     # ours: the learner sees the mask SGoLAM+ chose among (its no-path and give-up memory applied)
ppo:
  learning_rate: 0.0001  # ours: 5e-4 in the paper; fine-tuning a warm start takes smaller steps
  n_steps: 256           # ours: SB3's 2048 per env makes rollouts of many minutes here
  n_minibatches: 32      # ours: the paper's 128 would leave 4 samples per minibatch
  n_epochs: 4            # paper
  clip_range: 0.1        # paper
  ent_coef: 0.005        # paper
  gamma: 0.99            # paper: the discount of a decision of average duration
policy:
  encoder: small_cnn     # ours: the paper's ResNet-18 ("resnet18") trains at ~6 samples/s on CPU
  features_dim: 256
  share_features_extractor: false  # ours: actor and critic each on its own extractor (docs/learning.md)
  net_arch: [64, 64]     # paper: two-layer 64-unit actor and critic
total_timesteps: 200000  # a ceiling: the shipped run stopped at the checkpoint its card names
n_envs: 2                # one per core
seed: 0
checkpoint_every: 2048   # every 4 rollouts
out: out/train/himos_selector_features
device: cpu
