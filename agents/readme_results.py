"""Paste generated result tables into README.md between ``<!-- results:NAME -->`` markers.

Run: ``python -m agents.readme_results --readme README.md reproduction=DIR/reproduction.md ...``;
every table the README quotes comes from a project command, never from typing.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path


def paste(readme: str, name: str, table: str) -> str:
    """Replace the block between ``<!-- results:name -->`` and ``<!-- /results:name -->``.

    :param readme: the README text.
    :param name: the block's name.
    :param table: the new content.
    :raises ValueError: if the README has no such block.
    """
    pattern = re.compile(rf"(<!-- results:{re.escape(name)} -->\n).*?(<!-- /results:{re.escape(name)} -->)", re.S)
    if not pattern.search(readme):
        raise ValueError(f"README has no block <!-- results:{name} --> ... <!-- /results:{name} -->")
    return pattern.sub(lambda match: match.group(1) + table.rstrip() + "\n" + match.group(2), readme)


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.readme_results", description=__doc__.split("\n\n")[0])
    parser.add_argument("--readme", default="README.md")
    parser.add_argument("blocks", nargs="+", help="NAME=FILE: the block's name and the generated markdown file")
    args = parser.parse_args(argv)
    path = Path(args.readme)
    text = path.read_text()
    for block in args.blocks:
        name, _, file = block.partition("=")
        text = paste(text, name, Path(file).read_text())
    path.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
