"""A Sphinx extension: write the generated pages before the sources are read.

- ``envs/generated/<Name>-v1.md``: one page per env id (:mod:`env_pages`);
- ``cli/generated/<command>.txt``: ``backlash <command> --help`` as the parser prints it;
- ``policies/generated/presets_<name>.md``: each preset's constants per env id, as a table;
- the env class's Markdown docstring is replaced, in the API reference, by a link to those pages
  (its sections are Markdown for Gymnasium's layout; the pages render them).
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import Any

from env_pages import write_env_pages

COMMANDS = ("list", "train", "evaluate", "compare", "score", "reproduce")


def _write_cli_help(out: Path) -> None:
    from agents.cli import build_parser

    out.mkdir(parents=True, exist_ok=True)
    parser = build_parser()
    subparsers = next(action for action in parser._actions if action.__class__.__name__ == "_SubParsersAction")
    (out / "backlash.txt").write_text(parser.format_help())
    for command in COMMANDS:
        (out / f"{command}.txt").write_text(subparsers.choices[command].format_help())
    for module in ("baselines.experiments.robustness", "agents.evaluation.learning_curves", "agents.experiments.readme_results"):
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer), contextlib.suppress(SystemExit):
            __import__(module, fromlist=["main"]).main(["--help"])
        (out / f"{module}.txt").write_text(buffer.getvalue())


#: The preset tables: file name -> the preset's name in :mod:`baselines.presets`.
PRESETS = {
    "scheme1": "SCHEME_I",
    "scheme2": "SCHEME_II",
    "scheme1_aw": "SCHEME_I_AW",
    "scheme2_aw": "SCHEME_II_AW",
    "pid": "PID_GAINS",
    "nmpc": "NMPC",
}


def preset_table(preset: dict[str, Any]) -> str:
    """A preset's constants as a markdown table, one column per env id.

    :param preset: env id -> a constants dataclass.
    """
    import dataclasses

    env_ids = list(preset)
    names = [field.name for field in dataclasses.fields(preset[env_ids[0]])]
    lines = ["| constant | " + " | ".join(f"`{env_id}`" for env_id in env_ids) + " |", "|---|" + "---|" * len(env_ids)]
    for name in names:
        lines.append(f"| `{name}` | " + " | ".join(f"`{getattr(preset[env_id], name)!r}`" for env_id in env_ids) + " |")
    return "\n".join(lines) + "\n"


def _write_preset_tables(out: Path) -> None:
    from baselines import presets

    out.mkdir(parents=True, exist_ok=True)
    for file, name in PRESETS.items():
        (out / f"presets_{file}.md").write_text(preset_table(getattr(presets, name)))


def _on_builder_inited(app: Any) -> None:
    source = Path(app.srcdir)
    write_env_pages(source / "envs" / "generated")
    _write_cli_help(source / "cli" / "generated")
    _write_preset_tables(source / "policies" / "generated")


def _env_docstring(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if name in ("backlash_envs.BacklashTrackingEnv", "backlash_envs.tracking_env.BacklashTrackingEnv"):
        lines[:] = [
            "The Gymnasium env: a strict-feedback plant driven through an asymmetric backlash actuator.",
            "",
            "Its Description, spaces, reward, starting state, episode end, arguments and version history",
            "are on the env pages (:doc:`/envs/index`), rendered from this class's docstring.",
        ]


def setup(app: Any) -> dict[str, Any]:
    """Register the hooks.

    :param app: the Sphinx application.
    """
    app.connect("builder-inited", _on_builder_inited)
    app.connect("autodoc-process-docstring", _env_docstring)
    return {"parallel_read_safe": True, "version": "1"}
