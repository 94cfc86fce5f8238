"""Skills: reusable subpolicies with a declared contract (paper Sec. IV-B, design.md section 1).

A skill is contract + behaviour. The contract (:mod:`.contract`) declares, as data, the
skill's parameters, its preconditions, its effects on success and how it can fail; the
behaviour moves the robot, updates the map and reports an :class:`~.outcome.SkillOutcome`.
The same contract gives the selector its valid-action mask, guards execution in the tree,
and checks a claimed success.
"""
