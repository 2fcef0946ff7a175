"""docs/cosim.md's pytest example (snapshot, branch, compare), run as the page shows it: the
code block after the `example: branching` marker, executed and its tests called."""
from __future__ import annotations

import re
from pathlib import Path

PAGE = Path(__file__).resolve().parents[2] / "docs" / "cosim.md"


def test_the_docs_branching_example_runs_as_written():
    text = PAGE.read_text()
    block = re.search(r"<!-- example: branching -->\s*```python\n(.*?)```", text, re.S)
    assert block, "docs/cosim.md lost its branching example"
    namespace: dict = {}
    exec(compile(block.group(1), f"{PAGE}:branching", "exec"), namespace)
    tests = [f for name, f in namespace.items() if name.startswith("test_") and callable(f)]
    assert tests
    for test in tests:
        test()
