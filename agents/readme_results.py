"""Regenerate the result tables that README.md quotes, and paste them between its
``<!-- results:NAME -->`` markers: every number the README quotes comes from a project command.

Run: ``python -m agents.readme_results --out runs/readme`` (about 15 minutes on 2 cores), or paste
tables already made: ``python -m agents.readme_results --paste reproduction=DIR/reproduction.md ...``.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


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


def regenerate(out: Path) -> dict[str, Path]:
    """Run every command whose output the README quotes, each into its own folder under ``out``.

    :param out: a new or empty folder.
    :return: block name -> the markdown file it takes.
    """
    from agents import learning_curves
    from agents.comparison import DEFAULT_SCENARIOS, compare
    from backlash_envs.registration import ENV_IDS
    from baselines import reproduce, robustness
    from baselines.output_dir import prepare_output_dir

    out = prepare_output_dir(out)
    reproduce.main(["--out", str(out / "reproduction")])
    reproduce.main(["--out", str(out / "reproduction-default-dt"), "--dt", "0.01"])
    robustness.main(["--out", str(out / "robustness")])
    compare(list(ENV_IDS), None, DEFAULT_SCENARIOS, out / "comparison")
    learning_curves.main(["--out", str(out / "learning-curves")])
    subprocess.run([sys.executable, "run_all.py", "--out", str((out / "benchmarks.md").resolve())], cwd=ROOT / "benchmarks", check=True)
    return {
        "reproduction": out / "reproduction" / "reproduction.md",
        "reproduction_default_dt": out / "reproduction-default-dt" / "reproduction.md",
        "robustness": out / "robustness" / "robustness.md",
        "initial_error": out / "robustness" / "initial_error.md",
        "held_out": out / "robustness" / "held_out.md",
        "comparison": out / "comparison" / "results.md",
        "learning_curves": out / "learning-curves" / "learning_curves.md",
        "benchmarks": out / "benchmarks.md",
    }


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.readme_results", description=__doc__.split("\n\n")[0])
    parser.add_argument("--readme", default=str(ROOT / "README.md"))
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="regenerate every table into this new folder, then paste")
    group.add_argument("--paste", nargs="+", metavar="NAME=FILE", help="paste tables already made")
    args = parser.parse_args(argv)
    blocks = regenerate(Path(args.out)) if args.out else {name: Path(file) for name, _, file in (b.partition("=") for b in args.paste)}
    path = Path(args.readme)
    text = path.read_text()
    for name, file in blocks.items():
        text = paste(text, name, file.read_text())
    path.write_text(text)
    print(f"pasted {', '.join(blocks)} into {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
