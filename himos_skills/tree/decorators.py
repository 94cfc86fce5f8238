"""Decorators that count low-level steps rather than seconds.

py_trees' ``Timeout`` measures wall-clock time, which would make a tree behave differently on
a fast and a slow machine. In a skill tree a tick is one low-level step, so a timeout counted
in ticks is a budget in steps, the same everywhere.
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class StepTimeout(py_trees.decorators.Decorator):
    """Fails, stopping its child, when the child is still RUNNING after ``steps`` ticks.

    The count restarts whenever the decorator is entered afresh (after it returned, or was
    interrupted), as py_trees' ``Timeout`` restarts its clock. In a tree::

        timeout:
          steps: 600
          child: {include: greedy.yaml}
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, steps: int) -> None:
        super().__init__(name=name, child=child)
        self.steps = steps
        self.ticks = 0

    def initialise(self) -> None:
        self.ticks = 0
        self.feedback_message = ""

    def update(self) -> Status:
        self.ticks += 1
        if self.decorated.status == Status.RUNNING and self.ticks >= self.steps:
            self.feedback_message = f"timed out after {self.steps} steps"
            self.decorated.stop(Status.INVALID)  # cancels a running skill cleanly
            return Status.FAILURE
        if self.decorated.status == Status.RUNNING:
            self.feedback_message = f"{self.steps - self.ticks} steps left"
        return self.decorated.status
