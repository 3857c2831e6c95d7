"""Markdown tables of the benchmark's summaries, with one formatter for every number they print."""

from __future__ import annotations

import math
from typing import Any

from agents.common.names import AGENT_NAMES, IMITATION_AGENTS, SUPERVISED_AGENTS
from backlash_envs.metrics import LOST_TRACKING
from backlash_envs.registration import version_of
from baselines.factory import knows as baseline_knows

#: The learned agents that had neither a teacher nor a model (the headline shows the best of them).
UNTAUGHT_AGENTS = tuple(name for name in (*AGENT_NAMES, *SUPERVISED_AGENTS) if name not in IMITATION_AGENTS)


def knowledge_of(name: str) -> str:
    """What policy ``name`` is told of the plant: an imitation agent its teacher's model
    (``ampc``: the nominal model, through ``nmpc``), any other as :func:`baselines.factory.knows` says.

    :param name: a policy's name.
    """
    return f"the nominal model, taught by {IMITATION_AGENTS[name]}" if name in IMITATION_AGENTS else baseline_knows(name)


def format_cell(value: float | None, digits: str = ".4f") -> str:
    """A table's number: ``n/a`` for a missing or undefined value, ``inf`` for a diverged one.

    :param value: the number.
    :param digits: its format (``".4f"``, ``".0f"``, ...).
    """
    if value is None or math.isnan(value):
        return "n/a"
    return "inf" if math.isinf(value) else format(value, digits)


def number(value: float | None) -> str:
    """An error figure: four decimals, or three significant digits below 1e-3.

    :param value: the number.
    """
    return format_cell(value, ".2e" if value is not None and 0.0 < abs(value) < 1e-3 else ".4f")


def interval(entry: dict[str, Any], metric: str) -> str:
    """``IQM [lo, hi]`` of ``metric`` in a summary row.

    :param entry: a row of :func:`agents.evaluation.summary.summarize`.
    :param metric: ``rmse_ss`` or ``max_abs_ss``.
    """
    return f"{number(entry[f'{metric}_iqm'])} [{number(entry[f'{metric}_lo'])}, {number(entry[f'{metric}_hi'])}]"


def failed_cell(entry: dict[str, Any]) -> str:
    """The share of failed episodes (diverged or lost tracking) with its Wilson interval and the
    share that lost tracking where any did, or ``n/a``.

    :param entry: a row of :func:`agents.evaluation.summary.summarize`.
    """
    if math.isnan(entry["failed_rate"]):
        return "n/a"
    lost = entry["lost_rate"]
    return f"{entry['failed_rate']:.2f} [{entry['failed_lo']:.2f}, {entry['failed_hi']:.2f}]" + (f", {share(lost)} lost" if lost > 0.0 else "")


def reward_cell(entry: dict[str, Any]) -> str:
    """The mean reward per step: its IQM [95 % interval] and mean, or ``n/a``.

    :param entry: a row of :func:`agents.evaluation.summary.summarize`.
    """
    if math.isnan(entry["reward_iqm"]):
        return "n/a"
    return f"{entry['reward_iqm']:.4f} [{entry['reward_lo']:.4f}, {entry['reward_hi']:.4f}], mean {entry['reward_mean']:.4f}"


def policy_label(entry: dict[str, Any]) -> str:
    """The policy's name, marked when it reads the hidden state, and when it trained on another
    version of the task than the row's (a v0 agent on a v1 task, until its v1 retraining).

    :param entry: a summary row.
    """
    label = f"{entry['policy']} (*privileged*)" if entry["privileged"] else entry["policy"]
    trained = entry.get("trained_on") or ""
    return label + (f" (*trained on {trained}*)" if trained and trained != version_of(entry["env"]) else "")


def settings_text(env_kwargs: dict[str, Any] | None) -> str:
    """The caption's env settings: the ids' defaults, or those with the keywords given on top.

    :param env_kwargs: ``--env-kwargs``, or ``None``.
    """
    if not env_kwargs:
        return "default env settings (dt = 0.01 s, 20 s)"
    return "env settings: the ids' defaults with " + ", ".join(f"{key} = {value!r}" for key, value in sorted(env_kwargs.items()))


def results_table(summary: list[dict[str, Any]], scenarios: int, env_kwargs: dict[str, Any] | None = None) -> str:
    """The summary as markdown.

    :param summary: from :func:`agents.evaluation.summary.summarize`.
    :param scenarios: test scenarios per seed.
    :param env_kwargs: the keywords every env was made with on top of its id's (``--env-kwargs``).
    """
    lines = [
        f"Test split: {scenarios} held-out randomised scenario{'s' if scenarios != 1 else ''} per seed (`backlash_envs.suites`, never "
        f"used for training or tuning), {settings_text(env_kwargs)}; steady state t >= 10 s. IQM: interquartile mean over seeds x "
        f"scenarios, [95 % stratified-bootstrap interval]; a failed episode (diverged, or lost tracking: steady-state max|e| above "
        f"{LOST_TRACKING}) counts as +inf (a row whose IQM is inf failed on more than a quarter of its episodes). Failed: share with "
        "its 95 % Wilson interval, and the share of it that lost tracking. Reward: the env's mean reward per step over the "
        "episode (its return over the episode's full length), as earned. Paper: the paper's scenario, mean over seeds. "
        "*privileged*: reads the hidden state (a reference, not a controller). Knows: what the policy is told of the plant beyond "
        "the observation (a nominal model is the keywords' plant, never an episode's draw).",
        "",
        "| env | policy | knows | seeds | episodes | failed | rmse_ss IQM | max_abs_ss IQM | rmse_ss mean | tv_rate median (1/s) | reward per step | peak v | rmse_ss (paper) | max_abs_ss (paper) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in summary:
        lines.append(
            f"| {entry['env'].split('/')[-1]} | {policy_label(entry)} | {knowledge_of(entry['policy'])} | {entry['seeds']:.0f} | {entry['episodes']:.0f} | {failed_cell(entry)} | "
            f"{interval(entry, 'rmse_ss')} | {interval(entry, 'max_abs_ss')} | "
            f"{number(entry['rmse_ss_mean'])} | {format_cell(entry['tv_rate_median'], '.0f')} | {reward_cell(entry)} | {format_cell(entry['peak_v'], '.0f')} | "
            f"{number(entry['paper_rmse_ss'])} | {number(entry['paper_max_abs_ss'])} |"
        )
    return "\n".join(lines) + "\n"


def matrix_tables(summary: list[dict[str, Any]], scenarios: int, descriptions: dict[str, str]) -> str:
    """The robustness matrix as markdown: per task, policy x split tables of the rmse_ss IQM
    [95 % interval], the failed share [Wilson 95 %], the median tv_rate and the mean reward per step's IQM.

    :param summary: rows of :func:`agents.evaluation.summary.summarize` over several splits.
    :param scenarios: scenarios per split and seed.
    :param descriptions: split -> what it moves, and by how much.
    """
    splits = list(dict.fromkeys(entry["split"] for entry in summary))
    lines = [
        f"Robustness matrix: every policy on {scenarios} held-out scenarios per split and seed. `test` is the training "
        "distribution; every other split moves one axis beyond it (below); no agent trained and no preset or model was selected "
        "on any of them. rmse_ss IQM over seeds x scenarios [95 % stratified-bootstrap interval], a failed episode (diverged or lost "
        "tracking) counting as +inf; failed: share [95 % Wilson interval] and the share that lost tracking; tv_rate: median over "
        "episodes, 1/s; reward: the mean reward per step's IQM [95 % interval], mean.",
        "",
    ]
    lines += [f"- `{split}`: {descriptions[split]}" for split in splits if split in descriptions]
    header = "| policy | " + " | ".join(f"`{split}`" for split in splits) + " |"
    rule = "|---|" + "---|" * len(splits)
    figures = (
        ("rmse_ss IQM", lambda entry: interval(entry, "rmse_ss")),
        ("failed", failed_cell),
        ("median tv_rate (1/s)", lambda entry: format_cell(entry["tv_rate_median"], ".0f")),
        ("reward per step", reward_cell),
    )
    for env_id in dict.fromkeys(entry["env"] for entry in summary):
        rows = [entry for entry in summary if entry["env"] == env_id]
        cell = {(entry["policy"], entry["split"]): entry for entry in rows}
        for title, show in figures:
            lines += ["", f"{env_id.split('/')[-1]}, {title}:", "", header, rule]
            for name in dict.fromkeys(entry["policy"] for entry in rows):
                label = policy_label(next(entry for entry in rows if entry["policy"] == name))
                lines.append(f"| {label} | " + " | ".join(show(cell[name, split]) if (name, split) in cell else "n/a" for split in splits) + " |")
    return "\n".join(lines) + "\n"


#: The target of a policy that holds everywhere, against ``scheme1_aw`` on the same task and split:
#: no failure (diverged or lost), at most this share of its rmse_ss IQM, at most this multiple of its median tv_rate.
HOLDS_ERROR, HOLDS_ACTIVITY = 0.5, 1.5
#: The splits drawn from the training distribution (``nominal_plant``: its nominal plant); the others are off it.
IN_DISTRIBUTION = ("test", "nominal_plant")
#: The policies whose cells the comparison counts against that target (``holds_everywhere.md``).
HOLDS_POLICIES = ("simplex_sac", "ampc")


def holds_everywhere(summary: list[dict[str, Any]], policy: str = "simplex_sac", reference: str = "scheme1_aw") -> str:
    """The sentence that counts the split x task cells where ``policy`` meets the target of a policy
    that holds everywhere (:data:`HOLDS_ERROR`, :data:`HOLDS_ACTIVITY`, no failure) against
    ``reference``, and names the misses; empty if the summary has no cell of ``policy``.

    :param summary: the comparison's rows (:func:`agents.evaluation.summary.summarize`, or ``results.csv`` read back).
    :param policy: the policy judged.
    :param reference: the controller it is judged against.
    """
    rows = {(entry["env"], entry["policy"], entry["split"]): entry for entry in summary}
    cells = [(env, split) for env, name, split in rows if name == policy and (env, reference, split) in rows]
    misses: dict[str, list[str]] = {}
    for env, split in cells:
        mine, theirs = rows[(env, policy, split)], rows[(env, reference, split)]
        met = (
            mine["failed_rate"] == 0.0
            and mine["rmse_ss_iqm"] <= HOLDS_ERROR * theirs["rmse_ss_iqm"]
            and mine["tv_rate_median"] <= HOLDS_ACTIVITY * theirs["tv_rate_median"]
        )
        if not met:
            misses.setdefault(split, []).append(env.split("/")[-1])
    if not cells:
        return ""
    met_count = len(cells) - sum(map(len, misses.values()))
    off = [cell for cell in cells if cell[1] not in IN_DISTRIBUTION]
    off_met = len(off) - sum(len(envs) for split, envs in misses.items() if split not in IN_DISTRIBUTION)
    missed = "; ".join(f"`{split}` ({', '.join(envs)})" for split, envs in misses.items())
    return (
        f"`{policy}` meets it on {met_count} of the {len(cells)} split x task cells"
        + (f" ({off_met} of the {len(off)} off the distribution)" if off and len(off) < len(cells) else "")
        + (f" and misses on {missed}." if misses else ".")
    )


def holds_sentences(summary: list[dict[str, Any]]) -> str:
    """:func:`holds_everywhere`'s sentence for each of :data:`HOLDS_POLICIES` the summary holds, one
    paragraph each (``holds_everywhere.md``, the README's count).

    :param summary: the comparison's rows.
    """
    return "\n\n".join(sentence for sentence in (holds_everywhere(summary, policy) for policy in HOLDS_POLICIES) if sentence)


#: The splits the headline reads beside ``test``: where the policies' model of the plant is wrong.
MODEL_ERROR_SPLITS = ("plant_mismatch", "friction")


def share(rate: float) -> str:
    """A share of episodes: two decimals, three below 0.01 (one failure in 500 is 0.002, never 0.00).

    :param rate: the share, in [0, 1].
    """
    return f"{rate:.3f}" if 0.0 < rate < 0.01 else f"{rate:.2f}"


def headline_cell(entry: dict[str, Any] | None) -> str:
    """A headline's figure: the rmse_ss IQM [95 % CI], the failed share where any failed (and the
    share that lost tracking), and the mean reward per step's IQM.

    :param entry: a summary row, or ``None`` where the policy was not scored.
    """
    if entry is None:
        return "not scored"
    rate, lost = entry["failed_rate"], entry["lost_rate"]
    failures = f", {share(rate)} failed" + (f" ({share(lost)} lost)" if lost > 0.0 else "") if rate > 0.0 else ""
    return interval(entry, "rmse_ss") + failures + f"; reward {format_cell(entry['reward_iqm'], '.3f')}"


def headline_table(summary: list[dict[str, Any]], best: int = 3, references: tuple[str, ...] = ("scheme1_aw", "oracle")) -> str:
    """The README's compact table: per task, the ``best`` policies by rmse_ss IQM (the privileged
    ones aside) on the test split and on each model-error split the summary holds
    (:data:`MODEL_ERROR_SPLITS`), the best of :data:`UNTAUGHT_AGENTS` on each, and the ``references`` (the strongest controller, the oracle's
    bound); a column per split, so that what leads with an exact model and with a wrong one stand
    side by side.

    :param summary: the comparison's rows.
    :param best: how many of the best non-privileged policies per task and split.
    :param references: policies shown whatever their rank.
    """
    splits = ["test", *(split for split in MODEL_ERROR_SPLITS if any(entry.get("split") == split for entry in summary))]
    titles = " | ".join(f"`{split}` rmse_ss IQM [95 % CI]" for split in splits)
    lines = [f"| task | policy | knows | seeds | {titles} | tv_rate median (1/s) |", "|---|---|---|---|" + "---|" * len(splits) + "---|"]
    cells = {(entry["env"], entry["policy"], entry.get("split", "test")): entry for entry in summary}
    tasks = list(dict.fromkeys(entry["env"] for entry in summary if entry.get("split", "test") == "test"))
    for task in tasks:
        rows = sorted(
            (entry for entry in summary if entry["env"] == task and entry.get("split", "test") == "test"),
            key=lambda entry: (entry["rmse_ss_iqm"], entry["policy"]),
        )
        leaders: set[str] = set()
        for split in splits:
            ranked = sorted(
                (entry for key, entry in cells.items() if key[0] == task and key[2] == split), key=lambda e: (e["rmse_ss_iqm"], e["policy"])
            )
            leaders.update([entry["policy"] for entry in ranked if not entry["privileged"]][:best])
            # And the best agent that learned without a teacher or a model: what RL alone reaches.
            leaders.update([entry["policy"] for entry in ranked if entry["policy"] in UNTAUGHT_AGENTS][:1])
        for entry in rows:
            if entry["policy"] in leaders or entry["policy"] in references:
                figures = " | ".join(headline_cell(cells.get((task, entry["policy"], split))) for split in splits)
                lines.append(
                    f"| {task.split('/')[-1]} | {policy_label(entry)} | {knowledge_of(entry['policy'])} | {entry['seeds']:.0f} | {figures} | "
                    f"{format_cell(entry['tv_rate_median'], '.0f')} |"
                )
    return "\n".join(lines) + "\n"


#: The reward's ranking rule: of two policies on one task and split where one has at most
#: :data:`RANKING_ERROR` of the other's rmse_ss IQM and at most :data:`RANKING_ACTIVITY` times its
#: median tv_rate, the more accurate one earns the higher mean reward per step.
RANKING_ERROR, RANKING_ACTIVITY = 0.5, 1.5


def ranking_pairs(summary: list[dict[str, Any]], split: str = "test") -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """The pairs ``(better, worse)`` of :data:`RANKING_ERROR`'s rule on ``split``, per task: ``better``
    has a finite rmse_ss IQM at most :data:`RANKING_ERROR` of ``worse``'s (failures counted) and a
    median tv_rate at most :data:`RANKING_ACTIVITY` times ``worse``'s.

    :param summary: the comparison's rows.
    :param split: the split.
    """
    rows = [entry for entry in summary if entry["split"] == split and not math.isnan(entry["reward_mean"])]
    return [
        (better, worse)
        for better in rows
        for worse in rows
        if better["env"] == worse["env"]
        and math.isfinite(better["rmse_ss_iqm"])
        and better["rmse_ss_iqm"] <= RANKING_ERROR * worse["rmse_ss_iqm"]
        and better["tv_rate_median"] <= RANKING_ACTIVITY * worse["tv_rate_median"]
    ]


def ranking_table(summary: list[dict[str, Any]], split: str = "test") -> str:
    """Whether the reward ranks as the table does on ``split``: per task, the pairs of
    :func:`ranking_pairs`, how many the reward orders the other way, and each such pair with its
    figures (empty if the summary has no pair).

    :param summary: the comparison's rows.
    :param split: the split.
    """
    pairs = ranking_pairs(summary, split)
    if not pairs:
        return ""
    lines = [
        f"The reward against the table on `{split}`: of two policies where one has at most {RANKING_ERROR:g}x the other's rmse_ss IQM "
        f"(failures counted) and at most {RANKING_ACTIVITY:g}x its median tv_rate, the more accurate should earn the higher mean "
        "reward per step.",
        "",
        "| task | pairs | the reward against the table | smallest margin (reward per step) |",
        "|---|---|---|---|",
    ]
    against = []
    for env_id in dict.fromkeys(better["env"] for better, _ in pairs):
        mine = [(better, worse) for better, worse in pairs if better["env"] == env_id]
        wrong = [(better, worse) for better, worse in mine if better["reward_mean"] <= worse["reward_mean"]]
        against += wrong
        better, worse = min(mine, key=lambda pair: pair[0]["reward_mean"] - pair[1]["reward_mean"])
        margin = better["reward_mean"] - worse["reward_mean"]
        lines.append(f"| {env_id.split('/')[-1]} | {len(mine)} | {len(wrong)} | {margin:+.4f} ({better['policy']} over {worse['policy']}) |")
    for better, worse in against:
        lines.append(
            f"\n- {better['env'].split('/')[-1]}: {better['policy']} (rmse_ss {number(better['rmse_ss_iqm'])}, tv_rate "
            f"{better['tv_rate_median']:.0f}, reward {better['reward_mean']:.4f}) earns no more than {worse['policy']} (rmse_ss "
            f"{number(worse['rmse_ss_iqm'])}, tv_rate {worse['tv_rate_median']:.0f}, reward {worse['reward_mean']:.4f})"
        )
    return "\n".join(lines) + "\n"


def ranking_tables(summary: list[dict[str, Any]]) -> str:
    """:func:`ranking_table` of every split the summary holds, ``test`` first (the rule's own split;
    the others lie off the training distribution: shown, not tuned for), those without a pair left out.

    :param summary: the comparison's rows.
    """
    splits = dict.fromkeys(["test", *(entry["split"] for entry in summary)])
    return "\n".join(filter(None, (ranking_table(summary, split) for split in splits)))
