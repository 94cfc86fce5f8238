# The shipped HIMOS selector: `himos train selector --config policies/configs/himos_selector.yaml`
# The paper's hyperparameters (supplementary, Table "Hyperparameters") except where a CPU
# cannot afford them; each departure says so. Keys left out take the paper's defaults
# (himos_skills/learning/config.py).
env:
  split: seen            # train on the seen apartments (Sec. V-A)
  mode: train            # teleporting navigation along waypoints, magic opening (Sec. IV-D)
  map_size: 84           # ours: 224 in the paper; 84 keeps the small CNN at ~800 samples/s
  frontier_strategy: nearest
  # frozen during training: the rule-based explorer (the learned one trained alongside; docs/learning.md)
  local_policy: himos_skills.skills.policies.reactive_explorer:ReactiveExplorer
ablation:
  masking: true          # invalid action masking (Sec. IV-C)
  no_frontier: false
  no_local: false
ppo:
  learning_rate: 0.0005  # paper
  n_steps: 256           # ours: SB3's 2048 per env makes rollouts of many minutes here
  n_minibatches: 32      # ours: the paper's 128 would leave 4 samples per minibatch
  n_epochs: 4            # paper
  clip_range: 0.1        # paper
  ent_coef: 0.005        # paper
  gamma: 0.99            # paper: the discount of a decision of average duration
  # discount_n: left out, so it follows the ablation: 7, or 10 with no_local (paper)
policy:
  encoder: small_cnn     # ours: the paper's ResNet-18 ("resnet18") trains at ~6 samples/s on CPU
  features_dim: 256
  net_arch: [64, 64]     # paper: two-layer 64-unit actor and critic
total_timesteps: 200000   # a ceiling: the shipped run stopped at the checkpoint its card names
n_envs: 2                # one per core
seed: 0
checkpoint_every: 2048   # every 4 rollouts
out: out/train/himos_selector
device: cpu
