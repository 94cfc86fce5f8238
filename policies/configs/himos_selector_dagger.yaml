# HIMOS selector warm-started from SGoLAM+ with DAgger (ours):
# `himos train selector --config policies/configs/himos_selector_dagger.yaml`
# As himos_selector_features.yaml with one key more, imitation.dagger_rounds: after the fit on
# SGoLAM+'s own episodes, the fitted policy drives two rounds of 6000 decisions (argmax, as the
# learned backend decides) while SGoLAM+ labels each state it reaches, and the fit goes on over
# all of them. Fitted on SGoLAM+'s episodes only, the policy repeated 91 % of its choices there
# and still fell to 91.3 % / 39.8 on the unseen split against SGoLAM+'s 97.6 / 53.3: its own
# mistakes lead it to states SGoLAM+ never shows (its failures end in tens of local
# explorations in a row), and DAgger labels exactly those.
# Every other key, and why it is set so: himos_selector_features.yaml.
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
  dagger_rounds: 2       # ours: the fitted policy drives, SGoLAM+ labels, refit on all (DAgger; docs/learning.md)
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
out: out/train/himos_selector_dagger
device: cpu
