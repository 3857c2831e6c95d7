import pytest

from agents.readme_results import main, paste


def test_paste_replaces_only_its_block():
    readme = "intro\n<!-- results:a -->\nold\n<!-- /results:a -->\n<!-- results:b -->\nkeep\n<!-- /results:b -->\n"
    updated = paste(readme, "a", "| new |\n")
    assert "| new |" in updated and "old" not in updated and "keep" in updated
    assert paste(updated, "a", "| new |\n") == updated


def test_paste_needs_the_block(tmp_path):
    with pytest.raises(ValueError, match="results:c"):
        paste("no blocks", "c", "x")
    readme, table = tmp_path / "README.md", tmp_path / "t.md"
    readme.write_text("<!-- results:t -->\n<!-- /results:t -->\n")
    table.write_text("| 1 |\n")
    assert main(["--readme", str(readme), "--paste", f"t={table}"]) == 0
    assert "| 1 |" in readme.read_text()
