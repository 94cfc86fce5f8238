# Ablation "without invalid action masking" (paper Sec. V-B, "w/o IAM"): the HIMOS tree with the
# selector trained without masking (policies/configs/himos_selector_no_masking.yaml). The policy is
# offered all 12 actions; an invalid choice costs one idle step and -2.5, recorded as the skill
# 'invalid_choice', as in training. It samples from the policy (deterministic: false): argmax went
# round cycles of invalid choices (4.2 % success on seen against 97.9 % sampling; chosen on seen,
# docs/results.md "Ablations"). Otherwise as trees/himos.yaml.
tree: himos_no_masking
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    config: {policy: policies/himos_selector_no_masking/policy.zip, masking: false, deterministic: false}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
