"""The README's quickstart runs as printed."""

import contextlib
import io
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
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile("\n".join(blocks), "README quickstart", "exec"), namespace)
    assert namespace["metrics"] and len(namespace["metrics"]) == 100
    assert namespace["trajectory"]["diverged"].sum() == 0
    # Every snippet prints what it computes: the band, the names and u, then each policy's IQM.
    lines = printed.getvalue().splitlines()
    assert len(lines) == 4 and lines[2].startswith("scheme1_aw ") and lines[3].startswith("sac ")
    assert 0.0 < float(lines[3].split()[1]) < float(lines[2].split()[1])
