"""The built-in skills: the paper's subpolicies (Sec. IV-B)."""

from himos_skills.skills.builtin.frontier_exploration import FrontierExploration
from himos_skills.skills.builtin.local_exploration import LocalExploration
from himos_skills.skills.builtin.navigate_to_instance import NavigateToInstance
from himos_skills.skills.builtin.open_instance import OpenInstance

BUILTIN_SKILLS = {cls.name: cls for cls in (LocalExploration, FrontierExploration, NavigateToInstance, OpenInstance)}

__all__ = ["BUILTIN_SKILLS", "FrontierExploration", "LocalExploration", "NavigateToInstance", "OpenInstance"]
