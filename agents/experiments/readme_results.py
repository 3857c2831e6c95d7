"""Regenerate the result tables that README.md and the documentation's results page quote, and
paste them between their ``<!-- results:NAME -->`` markers: every number either quotes comes from a
project command. The figures beside each table are copied into ``docs/figures``, and the
comparison's ``results.csv`` into the package (:data:`agents.evaluation.score.SHIPPED_RESULTS`), where
``backlash score`` reads the shipped rows.

Run: ``python -m agents.experiments.readme_results --out runs/readme`` (about 15 minutes on 2 cores), or paste
tables already made: ``python -m agents.experiments.readme_results --paste reproduction=DIR/reproduction.md ...``
(the figures are taken from the folder of each pasted file).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

from agents.evaluation.score import SHIPPED_RESULTS
from backlash_envs.registration import DRIVE_SCENARIOS, ENV_IDS

ROOT = Path(__file__).resolve().parents[2]

#: The files whose blocks are pasted: the README (the headline table) and the results page.
TARGETS = (ROOT / "README.md", ROOT / "docs" / "results.md")

#: Where the results page finds its figures.
FIGURE_DIR = ROOT / "docs" / "figures"

#: The tasks' short names, as the figures' file names carry them.
TASKS = tuple(env_id.split("/")[-1] for env_id in ENV_IDS)
#: The figures beside each block's table, by file name in that table's folder.
FIGURES = {
    "reproduction": ("fig3_example1_scheme1.png", "fig4_example1_scheme2.png", "fig6_robot_arm.png"),
    "robustness": ("robustness.png",),
    "initial_error": ("initial_error.png",),
    "comparison": tuple(f"{kind}_{task}.png" for kind in ("profiles", "distributions") for task in TASKS),
    "matrix": tuple(f"matrix_{task}.png" for task in TASKS),
    "learning_curves": tuple(f"learning_curves_{task}.png" for task in TASKS),
    "improvement": ("profiles_vs_nmpc.png",),
    "break_even": tuple(f"break_even_{task}.png" for task in TASKS),
    "drive_matrix": tuple(f"matrix_{env_id.split('/')[-1]}.png" for env_id in DRIVE_SCENARIOS),
}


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


def paste_everywhere(texts: dict[Path, str], name: str, table: str) -> dict[Path, str]:
    """Paste block ``name`` into every text that has it.

    :param texts: file -> its text.
    :param name: the block's name.
    :param table: the new content.
    :raises ValueError: if no text has the block.
    """
    holders = [path for path, text in texts.items() if f"<!-- results:{name} -->" in text]
    if not holders:
        raise ValueError(f"none of {[str(path) for path in texts]} has a block <!-- results:{name} -->")
    return {path: paste(text, name, table) if path in holders else text for path, text in texts.items()}


def copy_figures(name: str, table_file: Path, figure_dir: Path) -> list[Path]:
    """Copy the figures of block ``name`` from its table's folder into ``figure_dir``.

    :param name: the block's name.
    :param table_file: the pasted table (its folder holds the figures).
    :param figure_dir: where the results page finds them.
    :raises FileNotFoundError: naming a figure the folder lacks.
    """
    copied = []
    for figure in FIGURES.get(name, ()):
        source = table_file.parent / figure
        if not source.is_file():
            raise FileNotFoundError(f"block {name}: {source} is missing (the command that writes {table_file.name} also writes it)")
        figure_dir.mkdir(parents=True, exist_ok=True)
        copied.append(Path(shutil.copyfile(source, figure_dir / figure)))
    return copied


def ship_results(name: str, table_file: Path, shipped: Path) -> Path | None:
    """Copy the comparison's ``results.csv`` (beside its pasted table) to ``shipped``.

    :param name: the block's name (only ``comparison`` ships its rows).
    :param table_file: the pasted table.
    :param shipped: where ``backlash score`` reads the shipped rows.
    :raises FileNotFoundError: if the comparison's folder has no ``results.csv``.
    """
    if name != "comparison":
        return None
    source = table_file.parent / "results.csv"
    if not source.is_file():
        raise FileNotFoundError(f"block comparison: {source} is missing (backlash compare writes it beside {table_file.name})")
    shipped.parent.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copyfile(source, shipped))


def regenerate(out: Path) -> dict[str, Path]:
    """Run every command whose output the README quotes, each into its own folder under ``out``.

    :param out: a new or empty folder.
    :return: block name -> the markdown file it takes.
    """
    from agents.evaluation import learning_curves
    from agents.evaluation.comparison import compare
    from agents.evaluation.jobs import DEFAULT_SCENARIOS
    from agents.experiments import break_even, imitation_ablation, memory_ablation
    from baselines.experiments import reproduce, robustness
    from baselines.experiments.output_dir import prepare_output_dir

    out = prepare_output_dir(out)
    reproduce.main(["--out", str(out / "reproduction")])
    reproduce.main(["--out", str(out / "reproduction-default-dt"), "--dt", "0.01"])
    robustness.main(["--out", str(out / "robustness")])
    compare(list(ENV_IDS), None, DEFAULT_SCENARIOS, out / "comparison", splits=("all",))
    compare(list(DRIVE_SCENARIOS), None, DEFAULT_SCENARIOS, out / "drive", splits=("all",))
    learning_curves.main(["--out", str(out / "learning-curves")])
    ablation = bool(memory_ablation.ablation_tasks())
    if ablation:
        memory_ablation.main(["--out", str(out / "memory-ablation")])
    imitation_ablation.main(["--out", str(out / "imitation-ablation")])
    break_even.main(["--out", str(out / "break-even"), "--no-progress"])
    subprocess.run([sys.executable, "run_all.py", "--out", str((out / "benchmarks.md").resolve())], cwd=ROOT / "benchmarks", check=True)
    return (
        {
            "reproduction": out / "reproduction" / "reproduction.md",
            "reproduction_default_dt": out / "reproduction-default-dt" / "reproduction.md",
            "robustness": out / "robustness" / "robustness.md",
            "initial_error": out / "robustness" / "initial_error.md",
            "held_out": out / "robustness" / "held_out.md",
            "comparison": out / "comparison" / "results.md",
            "headline": out / "comparison" / "headline.md",
            "drive_headline": out / "drive" / "headline.md",
            "drive_matrix": out / "drive" / "matrix.md",
            "reward_ranking": out / "comparison" / "reward_ranking.md",
            "matrix": out / "comparison" / "matrix.md",
            "holds_everywhere": out / "comparison" / "holds_everywhere.md",
            "improvement": out / "comparison" / "improvement.md",
            "imitation_ablation": out / "imitation-ablation" / "imitation_ablation.md",
            "break_even": out / "break-even" / "break_even.md",
            "break_even_summary": out / "break-even" / "break_even_summary.md",
            "learning_curves": out / "learning-curves" / "learning_curves.md",
            "benchmarks": out / "benchmarks.md",
        }
        | ({"memory_ablation": out / "memory-ablation" / "memory_ablation.md"} if ablation else {})
        | ({"residual": out / "comparison" / "residual.md"} if (out / "comparison" / "residual.md").is_file() else {})
    )


def main(argv: list[str] | None = None) -> int:
    """The command line.

    :param argv: arguments (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m agents.experiments.readme_results", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--into", nargs="+", default=[str(path) for path in TARGETS], help="the files to paste into (default: README.md, docs/results.md)"
    )
    parser.add_argument("--figures", default=str(FIGURE_DIR), help="where the figures go (default: docs/figures)")
    parser.add_argument(
        "--shipped", default=str(SHIPPED_RESULTS), help="where the comparison's results.csv goes (default: the package's, read by backlash score)"
    )
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", help="regenerate every table into this new folder, then paste")
    group.add_argument("--paste", nargs="+", metavar="NAME=FILE", help="paste tables already made")
    args = parser.parse_args(argv)
    blocks = regenerate(Path(args.out)) if args.out else {name: Path(file) for name, _, file in (b.partition("=") for b in args.paste)}
    texts = {Path(path): Path(path).read_text() for path in args.into}
    for name, file in blocks.items():
        texts = paste_everywhere(texts, name, file.read_text())
        copy_figures(name, file, Path(args.figures))
        ship_results(name, file, Path(args.shipped))
    for path, text in texts.items():
        path.write_text(text)
    print(f"pasted {', '.join(blocks)} into {', '.join(str(path) for path in texts)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
