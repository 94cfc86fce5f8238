"""The interactive multi-object search task: goal, found rule, success, SPL (design.md section 2, 4)."""
