"""docs/plugins.md shows this package's code: every excerpt there is still in the file it names.

Each fenced block of the page whose first line is ``# from PATH`` must appear, line for line,
in PATH (relative to the repository), so the page cannot drift from the code these tests run.
"""

import re
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[3]
PAGE = REPOSITORY / "docs" / "plugins.md"
BLOCK = re.compile(r"^```\w*\n# from (\S+)\n(.*?)^```$", re.S | re.M)


def _excerpts() -> list[tuple[str, str]]:
    if not PAGE.exists():  # the package was copied out of the repository
        return []
    return BLOCK.findall(PAGE.read_text())


def test_the_page_shows_each_part_of_the_example() -> None:
    if not PAGE.exists():
        pytest.skip("docs/plugins.md is not beside this copy of the package")
    shown = {path for path, _ in _excerpts()}
    assert {
        "examples/himos_example_plugin/pyproject.toml",
        "examples/himos_example_plugin/himos_example_plugin/near_instance.py",
        "examples/himos_example_plugin/trees/plugin_condition.yaml",
        "examples/himos_example_plugin/himos_example_plugin/drive_forward.py",
        "examples/himos_example_plugin/himos_example_plugin/nearest_first.py",
    } <= shown


@pytest.mark.parametrize("path,excerpt", _excerpts() or [pytest.param("", "", marks=pytest.mark.skip("no page"))])
def test_each_excerpt_is_in_its_file(path: str, excerpt: str) -> None:
    source = (REPOSITORY / path).read_text()
    assert excerpt in source, f"docs/plugins.md shows code that is not in {path} any more: update the page"
