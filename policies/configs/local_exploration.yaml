# The shipped local exploration policy: `himos train local-exploration --config policies/configs/local_exploration.yaml`
# Pretraining task (paper Sec. IV-B): multi-object search in the seen apartments with the
# doors open and no containers, collision penalty -0.15. Keys left out take the defaults in
# himos_skills/learning/config.py (LocalTrainConfig); each departure for the CPU says so.
env:
  split: seen
  robot: tiago
  max_steps: 300          # ours: shorter episodes than the task's 500, more starts per hour
  collision_penalty: -0.15
  explored_reward: 0.05   # ours: dense reward per m^2 newly mapped (a few 1e5 steps on 2 cores)
imitation:                # ours: warm start from the rule-based explorer (docs/local_exploration.md)
  teacher: himos_skills.skills.policies.reactive_explorer:ReactiveExplorer
  steps: 16000            # demonstration steps; PPO from random weights learned nothing in 29k steps here
  epochs: 4
ppo:
  n_steps: 512            # per env; 1024 samples per update
  n_minibatches: 16       # 64 samples per minibatch
  n_epochs: 4             # ours: SB3's 10 epochs would double the update time on the CPU
  learning_rate: 0.0001  # ours: fine-tuning the warm-started actor gently
  clip_range: 0.1
  ent_coef: 0.005
  gamma: 0.99
policy:
  aux_weight: 0.1         # authors: direction head cross-entropy weight
  coarse_pool: 4          # ours: the 224x224 coarse map is pooled to 56x56 (0.26 m cells) before its CNN
  net_arch: [64, 64]      # paper: two 64-unit layers for actor and critic
total_timesteps: 1000000  # a ceiling: the shipped run stopped at the checkpoint its card names
n_envs: 2
seed: 0
checkpoint_every: 4096
out: out/train/local_exploration
device: cpu
