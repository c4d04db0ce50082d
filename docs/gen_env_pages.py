"""Generate the environment pages and the reference-policy page from the code itself.

Run by the ``mkdocs-gen-files`` plugin at every ``mkdocs build`` (see ``mkdocs.yml``); nothing
it writes is committed, so a page cannot drift from its env:

- ``envs/<name>.md`` for every entry of ``sc_envs.ENVS``: the registry entry, then the env
  class docstring in Gymnasium's layout (Description, Action Space, Observation Space,
  Rewards, Starting State, Episode End, Arguments, Version History, Example), with tables of
  the spaces read from an env made now (shape, dtype, low and high of every component, and
  the docstring's own entry for that component, with its unit or scale), and the ``info``
  keys of a seeded ``reset`` and ``step``;
- ``envs/index.md``, the list of the envs;
- ``policies.md``: the reference policies of ``baselines.policies.registry`` per env, the
  class behind each, what it reads from the env and its docstring's summary.

``tests/test_docs.py`` parses these pages back and compares them with the envs.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Iterator

import numpy as np
from gymnasium import spaces

import sc_envs
from baselines.policies.registry import applicable_policies, available_policies, make_policy

#: The sections of an env docstring, in Gymnasium's order.
SECTIONS = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State",
            "Episode End", "Arguments", "Version History", "Example")
#: The seed of the ``reset`` whose ``info`` keys a page lists.
INFO_SEED = 0
_INDEX = re.compile(r"^\s*(\d+)\s*(?:(?:-|–)\s*(\d+)|((?:\s*,\s*\d+)+))?\s*$")
_PROSE_ITEM = re.compile(r"(?:^|(?<=\n)|(?<=, ))(\d+)(?:-(\d+))?\s")


def page_name(env_id: str) -> str:
    """The file name (no suffix) of ``env_id``'s page: its name after the namespace."""
    return env_id.split("/")[-1]


def env_class(env_id: str) -> type:
    """The class an env of ``env_id`` is (for a Gymnasium id, the unwrapped class)."""
    env = sc_envs.make(env_id)
    try:
        return type(getattr(env, "unwrapped", env))
    finally:
        env.close()


def docstring_sections(doc: str) -> dict[str, str]:
    """``## Title`` -> body of an env docstring (the summary line under key "")."""
    sections: dict[str, str] = {}
    title = ""
    lines: list[str] = []
    for line in inspect.cleandoc(doc).splitlines():
        match = re.match(r"^## (.+)$", line)
        if match:
            sections[title] = "\n".join(lines).strip()
            title, lines = match.group(1).strip(), []
        else:
            lines.append(line)
    sections[title] = "\n".join(lines).strip()
    return sections


def parse_index(spec: str) -> list[int] | None:
    """Component indices of a table's index cell ("3", "0-2", "1, 2"), or None."""
    match = _INDEX.match(spec)
    if match is None:
        return None
    first = int(match.group(1))
    if match.group(2):
        return list(range(first, int(match.group(2)) + 1))
    if match.group(3):
        return [first, *(int(n) for n in re.findall(r"\d+", match.group(3)))]
    return [first]


def is_table_line(line: str) -> bool:
    """Whether ``line`` is a row of a Markdown table (``| ... |``)."""
    line = line.strip()
    return len(line) > 1 and line.startswith("|") and line.endswith("|")


def table_entries(text: str) -> tuple[list[str], list[tuple[list[int], list[str]]]]:
    """The header and the (indices, other cells) rows of the first Markdown table of
    ``text`` whose first column holds component indices."""
    rows = [line.strip() for line in text.splitlines() if is_table_line(line)]
    if len(rows) < 3:
        return [], []
    cells = [[c.strip() for c in row.strip("|").split("|")] for row in rows]
    header = cells[0][1:]
    entries = []
    for row in cells[2:]:
        indices = parse_index(row[0])
        if indices is not None:
            entries.append((indices, row[1:]))
    return header, entries


def prose_entries(text: str) -> list[tuple[list[int], list[str]]]:
    """Entries of a prose list "0 text, 1 text, 5-6 text": indices in order from 0, each
    item running to the next index (an index out of sequence is part of the text)."""
    matches, expected = [], 0
    for match in _PROSE_ITEM.finditer(text):
        if int(match.group(1)) == expected:
            matches.append(match)
            expected = int(match.group(2) or match.group(1)) + 1
    entries = []
    for i, match in enumerate(matches):
        end = matches[i + 1].start() if i + 1 < len(matches) else len(text)
        item = text[match.end():end]
        if i + 1 == len(matches):
            item = re.split(r"\.\s*\n|\n\s*\n", item)[0]
        first, last = int(match.group(1)), int(match.group(2) or match.group(1))
        entries.append((list(range(first, last + 1)),
                        [" ".join(item.split()).rstrip(",").strip()]))
    return entries


def component_entries(section: str) -> tuple[list[str], dict[int, list[str]]]:
    """The docstring's entry (its table's cells, or its prose item) for each component
    index a space section describes, and the column names of those entries."""
    header, entries = table_entries(section)
    if not entries:
        header, entries = ["observation"], prose_entries(section)
    by_index: dict[int, list[str]] = {}
    for indices, cells in entries:
        for i in indices:
            by_index.setdefault(i, cells)
    return header, by_index


def fmt(value: float) -> str:
    """A bound as the space holds it: shortest round-trip text of its dtype."""
    return str(value) if isinstance(value, np.generic) else repr(value)


def box_line(space: spaces.Space) -> str:
    if isinstance(space, spaces.Box):
        return f"`Box(shape={space.shape}, dtype={space.dtype})`"
    return f"`{space!r}`"


def space_table(space: spaces.Space, section: str | None) -> str:
    """The space of the env as a Markdown table, one row per component."""
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        return f"Generated from the env: {box_line(space)}."
    header, by_index = component_entries(section) if section else ([], {})
    head = ["index", *header, "low", "high"]
    lines = [f"Generated from the env: {box_line(space)}.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i in range(space.shape[0]):
        cells = by_index.get(i, [""] * len(header))
        cells = [*cells, *[""] * (len(header) - len(cells))][:len(header)]
        row = [str(i), *cells, fmt(space.low[i]), fmt(space.high[i])]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |")
    return "\n".join(lines)


def describe_value(value) -> str:
    if isinstance(value, np.ndarray):
        return f"array {value.shape} {value.dtype}"
    return type(value).__name__


def info_table(infos: dict[str, dict]) -> str:
    """``info`` keys (rows) of each call (columns) with the type of the value."""
    keys = list(dict.fromkeys(k for info in infos.values() for k in info))
    calls = list(infos)
    lines = ["| key | " + " | ".join(calls) + " |", "|---|" + "---|" * len(calls)]
    for key in keys:
        cells = [describe_value(infos[c][key]) if key in infos[c] else "–" for c in calls]
        lines.append(f"| `{key}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def env_facts(env_id: str) -> dict:
    """Spaces and ``info`` keys of an env of ``env_id`` made now with its defaults."""
    entry = sc_envs.ENVS[env_id]
    env = sc_envs.make(env_id)
    try:
        if entry.multi_agent:
            agents = list(env.possible_agents)
            first = agents[0]
            _, infos = env.reset(seed=INFO_SEED)
            actions = {a: env.action_space(a).sample() for a in env.agents}
            step_infos = env.step(actions)[-1]
            same = all(env.observation_space(a) == env.observation_space(first)
                       and env.action_space(a) == env.action_space(first) for a in agents)
            return {"agents": agents, "same_spaces": same,
                    "action": env.action_space(first), "observation": env.observation_space(first),
                    "state": getattr(env, "state_space", None),
                    "infos": {"reset": infos[first], "step": step_infos[first]}}
        _, reset_info = env.reset(seed=INFO_SEED)
        env.action_space.seed(INFO_SEED)
        step_info = env.step(env.action_space.sample())[-1]
        return {"action": env.action_space, "observation": env.observation_space,
                "infos": {"reset": reset_info, "step": step_info}}
    finally:
        env.close()


def entry_table(env_id: str) -> str:
    entry = sc_envs.ENVS[env_id]
    make = (f'gymnasium.make("{env_id}")' if not entry.multi_agent
            else f'sc_envs.make("{env_id}")')
    rows = [("id", f"`{env_id}`"), ("kind", entry.kind), ("make", f"`{make}`"),
            ("entry point", f"`{entry.entry_point}`")]
    if entry.vector_entry_point:
        rows.append(("vector entry point", f"`{entry.vector_entry_point}`"))
    if entry.max_episode_steps:
        rows.append(("max_episode_steps", str(entry.max_episode_steps)))
    metric = entry.main_metric
    rows.append(("main metric", f"`{metric.column}` ("
                 f"{'lower' if metric.lower_is_better else 'higher'} is better"
                 f"{', successful episodes only' if metric.successful_only else ''})"))
    rows.append(("reference policies", ", ".join(f"`{p}`" for p in applicable_policies(env_id))))
    return "| | |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in rows)


def without_table(text: str) -> str:
    """``text`` without its Markdown table lines."""
    return re.sub(r"\n{3,}", "\n\n", "\n".join(
        line for line in text.splitlines() if not is_table_line(line)))


def example_block(text: str) -> str:
    return "```pycon\n" + text.strip() + "\n```"


def env_page(env_id: str) -> str:
    """The Markdown page of ``env_id``."""
    entry = sc_envs.ENVS[env_id]
    cls = env_class(env_id)
    sections = docstring_sections(cls.__doc__ or "")
    facts = env_facts(env_id)
    out = [f"# {env_id}", "", f"{sections.get('', '')}", "",
           f"*{entry.summary}*; class `{cls.__module__}.{cls.__qualname__}`.", "",
           entry_table(env_id), ""]
    for title in SECTIONS:
        body = sections.get(title)
        if body is None:
            continue
        out += [f"## {title}", ""]
        if title == "Example":
            out.append(example_block(body))
        elif title == "Observation Space" and table_entries(body)[1]:
            out.append(without_table(body))  # its rows are in the generated table below
        else:
            out.append(body)
        out.append("")
        if title in ("Action Space", "Observation Space"):
            key = "action" if title == "Action Space" else "observation"
            if "agents" in facts:
                alike = "every agent alike" if facts["same_spaces"] else "the first agent"
                out += [f"Per agent ({len(facts['agents'])} agents at the defaults, {alike}).",
                        ""]
            out += [space_table(facts[key], body if key == "observation" else None), ""]
            if key == "observation" and facts.get("state") is not None:
                out += [f"Global state (`state_space`): {box_line(facts['state'])}.", ""]
        if title == "Episode End":
            out += ["## Info keys", "",
                    f"Generated from the env: the keys of `info` after `reset(seed={INFO_SEED})`"
                    " and one `step` of a sampled action" +
                    (" (the first agent's)" if "agents" in facts else "") + ".", "",
                    info_table(facts["infos"]), ""]
    return "\n".join(out).rstrip() + "\n"


def index_page() -> str:
    lines = ["# Environments", "",
             "Every page is generated at build time from the env registry (`sc_envs.ENVS`), "
             "the env class docstring and an env made with its defaults.", "",
             "| id | kind | task |", "|---|---|---|"]
    for env_id, entry in sc_envs.ENVS.items():
        lines.append(f"| [{env_id}]({page_name(env_id)}.md) | {entry.kind} | {entry.summary} |")
    return "\n".join(lines) + "\n"


def policy_needs(cls: type) -> str:
    """What a policy class reads from the env besides the observation (from its source)."""
    source = "\n".join(inspect.getsource(c) for c in cls.__mro__
                       if c.__module__.startswith("baselines."))
    needs = [text for name, text in (
        ("reference_problem", "the model: `env.unwrapped.reference_problem()`"),
        ("physical_state", "the float64 state: `env.unwrapped.physical_state()`"),
        ("solve", "a planner at `reset`")) if re.search(rf"\b{name}\w*\(", source)]
    return "; ".join(needs) or "the observation only"


def summary(cls: type) -> str:
    doc = inspect.getdoc(cls) or ""
    return " ".join(doc.split("\n\n")[0].split())


def policy_rows(env_id: str) -> Iterator[list[str]]:
    available = set(available_policies(env_id))
    for name in applicable_policies(env_id):
        if name == "sb3:PATH":
            yield [f"`{name}`", "`baselines.policies.sb3`", "the saved model and its "
                   "VecNormalize statistics", "a trained stable-baselines3 model", "yes"]
            continue
        cls = type(make_policy(name, env_id))
        yield [f"`{name}`", f"`{cls.__module__}.{cls.__qualname__}`", policy_needs(cls),
               summary(cls), "yes" if name in available else "no (modules missing)"]


def policies_page() -> str:
    lines = ["# Reference policies", "",
             "Generated at build time from `baselines.policies.registry`: every policy name "
             "that applies to each env, the class it makes, what that class reads from the "
             "env besides the observation (from its source) and its docstring's summary. "
             "Any of them runs with `sc-baselines evaluate --env ID --policy NAME` and "
             "implements the `Policy` protocol (`baselines.policy`).", ""]
    for env_id in sc_envs.ENVS:
        lines += [f"## {env_id}", "",
                  "| policy | class | needs | what it does | available here |",
                  "|---|---|---|---|---|"]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |"
                  for row in policy_rows(env_id)]
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    import mkdocs_gen_files

    with mkdocs_gen_files.open("envs/index.md", "w") as f:
        f.write(index_page())
    for env_id in sc_envs.ENVS:
        with mkdocs_gen_files.open(f"envs/{page_name(env_id)}.md", "w") as f:
            f.write(env_page(env_id))
    with mkdocs_gen_files.open("policies.md", "w") as f:
        f.write(policies_page())


if __name__ in {"__main__", "<run_path>"}:
    main()
