"""Every link of README.md resolves where people read it: a relative link names a file of the
repository (and its anchor, a heading there), so nothing is dead on GitHub."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def anchors(path: Path) -> set[str]:
    # GitHub's anchors: headings lower-cased, punctuation but - and _ dropped, spaces to -.
    headings = re.findall(r"^#+\s+(.*)$", path.read_text(), re.M)
    return {re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-") for heading in headings}


def test_every_relative_link_of_the_readme_resolves():
    readme = ROOT / "README.md"
    links = LINK.findall(readme.read_text())
    assert links
    for link in links:
        if re.match(r"^[a-z]+://", link) or link.startswith("mailto:"):
            continue
        target, _, anchor = link.partition("#")
        path = (readme.parent / target).resolve() if target else readme
        assert path.is_file(), f"README.md links {link!r}: {path.relative_to(ROOT)} is not a file of the repository"
        assert ROOT in path.parents or path == readme
        if anchor:
            assert anchor in anchors(path), f"README.md links {link!r}: no heading {anchor!r} in {path.name}"


def test_every_folder_the_readmes_layout_names_exists():
    text = (ROOT / "README.md").read_text()
    layout = text[text.index("## Layout") :]
    layout = layout[: layout.index("\n## ")] if "\n## " in layout else layout
    folders = re.findall(r"`([\w./-]+/)`", layout)
    assert len(folders) >= 12
    for folder in folders:
        assert (ROOT / folder).is_dir(), f"README.md's Layout names {folder}, which is not a folder of the repository"


def test_every_relative_link_of_the_docs_resolves_in_the_repository():
    # A page the docs build writes (docs/*/generated/) is linked by a Sphinx role, never by a path
    # that is dead in the repository.
    pages = [path for path in (ROOT / "docs").rglob("*.md") if "_build" not in path.parts and "generated" not in path.parts]
    links = [(page, link) for page in pages for link in LINK.findall(page.read_text())]
    assert len(links) > 40
    for page, link in links:
        if re.match(r"^[a-z]+://", link) or link.startswith(("mailto:", "#")):
            continue
        target = (page.parent / link.partition("#")[0]).resolve()
        assert target.exists(), f"{page.relative_to(ROOT)} links {link!r}: {target} is not in the repository"
