"""The README's quickstart runs as printed."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


@pytest.mark.slow
def test_quickstart_code_runs_as_printed():
    text = README.read_text()
    quickstart = text[text.index("## Quickstart") : text.index("## Tasks")]
    blocks = re.findall(r"```python\n(.*?)```", quickstart, re.S)
    assert len(blocks) == 2
    namespace: dict = {}
    exec(compile("\n".join(blocks), "README quickstart", "exec"), namespace)
    assert namespace["metrics"] and len(namespace["metrics"]) == 100
    assert namespace["trajectory"]["diverged"].sum() == 0
