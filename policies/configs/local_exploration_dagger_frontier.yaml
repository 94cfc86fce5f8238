# The DAgger local explorer with the expert's frontier drawn on the crops (issue #21):
# `himos train local-exploration --config policies/configs/local_exploration_dagger_frontier.yaml`.
# As local_exploration_dagger.yaml, but the crops show the frontier point the expert heads for
# (env.frontier: nearest), as a tree's crops show its frontier skill's point; 6 rounds of 12k steps.
# Pretraining task as policies/configs/local_exploration.yaml (paper Sec. IV-B: seen apartments,
# doors open, no containers). Instead of imitating ReactiveExplorer and then PPO, the policy is
# fitted by DAgger to the privileged, stateless expert (himos_skills/learning/privileged_expert.py:
# the nearest seen target by geodesic, else the nearest frontier); docs/local_exploration.md.
env:
  split: seen
  robot: tiago
  max_steps: 300          # ours, as the first local explorer: more starts per hour
  collision_penalty: -0.15
  explored_reward: 0.05
  frontier: nearest       # ours: the expert's frontier point drawn on the crops (the first runs drew none)
dagger:
  rounds: 6               # round 0 driven by the expert, then the policy drives
  steps_per_round: 12000  # labelled steps per round over both workers (72k in all)
  workers: 2
  beta: 1.0               # the expert's share of the driving in round 0, halved every round
  beta_decay: 0.5
  epochs: 3               # passes over all labels so far after each round
  batch_size: 256
  learning_rate: 0.0005
  mirror: true            # every state is also fitted mirrored left-right (the expert is symmetric)
ppo:                      # unused with total_timesteps 0; kept valid for a PPO phase after the warm start
  n_steps: 512
  n_minibatches: 16
  n_epochs: 4
  learning_rate: 0.0001
  clip_range: 0.1
  ent_coef: 0.005
  gamma: 0.99
policy:
  aux_weight: 0.1         # authors: direction head cross-entropy weight
  coarse_pool: 4          # ours: the 224x224 coarse map is pooled to 56x56 (0.26 m cells) before its CNN
  net_arch: [64, 64]      # paper: two 64-unit layers for actor and critic
  log_std_init: -1.0      # ours: the actor is fitted by likelihood; a narrower start needs fewer epochs to shrink
  read_velocities: false  # ours: the robot state's (v, w) entries read as zero; fitted to them, the first run copied its last command
total_timesteps: 0        # the DAgger policy alone (no PPO phase)
n_envs: 1                 # PPO's envs: none are stepped with total_timesteps 0
seed: 0
checkpoint_every: 4096
out: out/train/local_exploration_dagger_frontier
device: cpu
