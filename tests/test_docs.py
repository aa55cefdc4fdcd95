"""Docs that rot fail CI: every command the docs show is run, every figure they promise checked.

* Shell blocks (```sh / bash / shell / console) in ``README.md``, ``docs/*.md`` and
  ``missions/*/README.md``: each command line that starts with ``mavplan`` or
  ``.venv/bin/mavplan`` is run, in order per file, in one temporary directory per file (so a
  later command can use an earlier one's output). Arguments naming a file of the repository
  (``missions/…``) are resolved from the repository root; the files a command promises (``-o``,
  ``--preview``) must exist afterwards. Commands that need a vehicle (``upload``, ``download``,
  ``plan --upload``) go to MAVSDK's ``mission_raw_server`` (``tests/mavsdk_harness.py``) on a
  loopback port instead of the URL written; a ``download`` must give back the mission uploaded
  before it. A ``plan`` with ``--endurance`` / ``--max-items`` / ``--vehicles`` that needs k > 1
  sorties promises ``OUT-1 … OUT-k`` (``OUT-v1-1 …`` for a fleet) for each file it names and no
  ``OUT``: each ``.plan`` of them must say which sortie it is, and the sortie count it prints
  must be the files'. Other lines (``pip``, ``arducopter``, ``cd`` …) are not run. A plain
  block right after a shell block is the output its last command prints: each line must
  appear, in order.
* Synopsis blocks (plain ```): every ``--option`` written after ``mavplan SUBCOMMAND`` exists.
* ``Expected …: 13 sweeps, 57 items, ~3.0 km, ~265 photos, ground coverage 1.000, free-space
  coverage 1.000`` (also ``attainable 0.99``) in a mission's README is compared with ``mavplan
  info --json`` of the file its command plans (``~``: within 2 %); a parenthesis naming other
  options (``(`--planner grid`: 12 sweeps, …)``) is planned and checked too. ``km`` is the
  length of the mission as flown (``path_length_m``, takeoff climb included), the figure
  ``mavplan plan`` prints.
* ``docs/cli.md``'s reference section is generated from the argparse parser
  (``python tests/test_docs.py`` rewrites it) and must match it.
* Every ``--help`` fits one screen (≤ 40 lines of ≤ 100 columns) and shows an example.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from mavplan.cli import build_parser, main, option_synopsis, sortie_path
from mavplan.formats import read_mission

ROOT = Path(__file__).resolve().parents[1]
DOC_FILES = sorted(
    [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "missions").glob("*/README.md")]
)
SHELL_LANGS = {"sh", "bash", "shell", "console"}
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.S | re.M)
OUTPUT_OPTIONS = ("-o", "--output", "--preview")
URL_OPTIONS = {"upload": "--connect", "download": "--connect", "plan": "--upload"}
# `plan` options that may cut the survey into sorties, one file each.
SORTIE_OPTIONS = ("--endurance", "--max-items", "--vehicles")
CLI_BEGIN = "<!-- begin: generated from mavplan/cli.py by `python tests/test_docs.py` -->"
CLI_END = "<!-- end: generated -->"


@dataclass(frozen=True)
class Command:
    doc: Path
    line: int
    text: str
    argv: tuple[str, ...]  # after "mavplan"
    shown_output: tuple[str, ...] = ()  # a plain block right after the command's block

    def __str__(self) -> str:
        return f"{self.doc.relative_to(ROOT)}:{self.line}: {self.text}"


def blocks(text: str) -> list[tuple[str, int, str]]:
    """(language, line number of the block's first line, body) of each fenced block."""
    return [(m.group(1).lower(), text.count("\n", 0, m.start(2)) + 1, m.group(2))
            for m in FENCE.finditer(text)]  # fmt: skip


def shown_outputs(text: str) -> dict[int, tuple[str, ...]]:
    """{first line of a shell block: lines of the plain block right after it (nothing but blank
    lines between)}: the output the docs show for the block's last command."""
    matches = list(FENCE.finditer(text))
    return {text.count("\n", 0, m.start(2)) + 1: tuple(after.group(2).splitlines())
            for m, after in zip(matches, matches[1:])
            if m.group(1).lower() in SHELL_LANGS and not after.group(1)
            and not text[m.end():after.start()].strip()}  # fmt: skip


def logical_lines(body: str, first: int) -> list[tuple[int, str]]:
    """Lines with ``\\`` continuations joined, each with the number of its first line."""
    out: list[tuple[int, str]] = []
    pending, start = "", first
    for k, raw in enumerate(body.splitlines()):
        if not pending:
            start = first + k
        if raw.rstrip().endswith("\\"):
            pending += raw.rstrip()[:-1] + " "
            continue
        out.append((start, pending + raw))
        pending = ""
    if pending:
        out.append((start, pending))
    return out


def mavplan_commands(doc: Path) -> list[Command]:
    """The ``mavplan`` command lines of ``doc``'s shell blocks, in order."""
    commands: list[Command] = []
    source = doc.read_text()
    outputs = shown_outputs(source)
    for lang, first, body in blocks(source):
        if lang not in SHELL_LANGS:
            continue
        in_block = len(commands)
        for line, text in logical_lines(body, first):
            text = text.strip().removeprefix("$ ")
            tokens = shlex.split(text, comments=True)
            segment: list[str] = []
            for token in [*tokens, "&&"]:  # a && b ; c: each command on its own
                if token not in ("&&", "||", ";", "|"):
                    segment.append(token)
                    continue
                if segment and Path(segment[0]).name == "mavplan":
                    commands.append(Command(doc, line, text, tuple(segment[1:])))
                segment = []
        if first in outputs and len(commands) > in_block:
            last = commands[-1]
            commands[-1] = Command(last.doc, last.line, last.text, last.argv, outputs[first])
    return commands


def assert_output_shown(command: Command, out: str) -> None:
    """Each line the docs show appears in the command's output, in order; ``…`` stands for
    anything (a whole line of it: lines left out), and planning times are not compared."""
    def norm(line: str) -> str:
        return re.sub(r"planned in \d+(\.\d+)? s", "planned in … s", line.rstrip())

    actual = [norm(line) for line in out.splitlines()]
    at = 0
    for shown in command.shown_output:
        if shown.strip() in ("…", "..."):
            continue
        pattern = re.compile(".*".join(re.escape(part) for part in norm(shown).split("…")))
        at = next((k + 1 for k in range(at, len(actual)) if pattern.fullmatch(actual[k])), -1)
        assert at > 0, f"{command}\n  the docs show {shown!r}; it printed:\n{out}"


def needs_vehicle(argv: tuple[str, ...]) -> bool:
    return bool(argv) and (argv[0] in ("upload", "download") or "--upload" in argv)


def localised(argv: tuple[str, ...], url: str | None) -> list[str]:
    """Repository files resolved from the root; the vehicle URL replaced by the test vehicle's."""
    out: list[str] = []
    for k, arg in enumerate(argv):
        before = argv[k - 1] if k else ""
        if url and before == URL_OPTIONS.get(argv[0]):
            arg = url
        elif before not in OUTPUT_OPTIONS and "/" in arg and (ROOT / arg).exists():
            arg = str(ROOT / arg)
        out.append(arg)
    return out


def promised_files(argv: tuple[str, ...]) -> list[str]:
    return [argv[k + 1] for k, a in enumerate(argv[:-1])
            if a in OUTPUT_OPTIONS and "--help" not in argv]  # fmt: skip


def written_files(command: Command, where: Path, out: str) -> list[str]:
    """The files ``command`` promises (:func:`promised_files`), a sortie set's files in place of
    each name when the ``plan`` it is wrote one (checked: one set per name, each of the same
    sorties, no file under the name itself, labels and the printed count those of the set)."""
    argv = command.argv
    names = promised_files(argv)
    if argv[:1] != ("plan",) or not any(o in argv for o in SORTIE_OPTIONS):
        return names
    fleet = "--vehicles" in argv and int(argv[argv.index("--vehicles") + 1]) > 1
    sets = {name: sortie_set_files(name, where, fleet) for name in names}
    tags = {name: [tag for tag, _ in files] for name, files in sets.items()}
    main_tags = tags[output_of(argv)]
    if not main_tags:
        assert not re.search(r"^\d+ sorties, ", out, re.M), f"{command}\n  no sortie files"
        return names
    for name in names:
        assert tags[name] == main_tags, f"{command}\n  {name}: sorties {tags[name]}"
        assert not (where / name).exists(), f"{command}\n  wrote {name} as well as its sorties"
        if name.endswith(".plan"):
            for tag, path in sets[name]:
                block = read_mission(where / path).metadata
                assert [block.get("vehicle"), block.get("sortie")] == tag, f"{command}\n  {path}"
    printed = re.search(r"(\d+) sorties, ", out)
    assert printed is None or int(printed.group(1)) == len(main_tags), f"{command}\n  {out}"
    return [path for files in sets.values() for _, path in files]


def sortie_set_files(name: str, where: Path, fleet: bool) -> list[tuple[list, str]]:
    """([vehicle label, sortie label], file) of each file of the sortie set ``plan`` writes
    for ``name`` in ``where`` (``OUT-1`` …, or ``OUT-v1-1`` … for a fleet); [] for none."""
    found: list[tuple[list, str]] = []
    vehicles = [None]
    if fleet:
        vehicles = []
        while (where / sortie_path(name, 1, len(vehicles) + 1)).exists():
            vehicles.append(len(vehicles) + 1)
    for v in vehicles:
        count = 0
        while (where / sortie_path(name, count + 1, v)).exists():
            count += 1
        label = [v, len(vehicles)] if fleet else None
        found += [([label, [k, count]], sortie_path(name, k, v)) for k in range(1, count + 1)]
    return found if fleet or len(found) > 1 else []


def output_of(argv: tuple[str, ...]) -> str:
    """The value of ``-o`` / ``--output``."""
    return next(argv[k + 1] for k, a in enumerate(argv[:-1]) if a in ("-o", "--output"))


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``mavplan ARGV`` in this process: exit status, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse: --help, --version, usage errors
            code = exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 2
    return code, out.getvalue(), err.getvalue()


def test_the_docs_show_commands_to_run() -> None:
    """The extraction finds the commands the tutorial and the examples are made of (a change in
    how the docs write them must not quietly leave them untested)."""
    found = {doc.relative_to(ROOT).as_posix(): mavplan_commands(doc) for doc in DOC_FILES}
    tutorial = [c.argv[0] for c in found["docs/tutorial.md"]]
    assert {"plan", "preview", "info", "upload", "download"} <= set(tutorial)
    shown = {c.argv[0] for c in found["docs/tutorial.md"] if c.shown_output}
    assert {"plan", "info"} <= shown  # the outputs the tutorial shows are compared
    assert any(set(c.argv) & set(SORTIE_OPTIONS) and c.shown_output
               for c in found["docs/tutorial.md"])  # a sortie set, its files and lines  # fmt: skip
    for mission in (ROOT / "missions").glob("*/README.md"):
        assert any(c.argv[0] == "plan" for c in found[mission.relative_to(ROOT).as_posix()])
    assert any(c.argv[:1] == ("plan",) for c in found["README.md"])  # after `pip install … &&`


@pytest.mark.parametrize("doc", [d for d in DOC_FILES if mavplan_commands(d)],
                         ids=lambda d: d.relative_to(ROOT).as_posix())  # fmt: skip
def test_every_command_in_the_docs_runs(doc: Path, tmp_path: Path, monkeypatch) -> None:
    from mavsdk_harness import free_udp_port, mission_server

    monkeypatch.chdir(tmp_path)
    with contextlib.ExitStack() as vehicle:
        url: str | None = None
        uploaded: Path | None = None
        for command in mavplan_commands(doc):
            if needs_vehicle(command.argv) and url is None:
                port = free_udp_port()
                vehicle.enter_context(mission_server(port))
                url = f"udpin://127.0.0.1:{port}"
            argv = localised(command.argv, url)
            code, out, err = run_cli(argv)
            assert code == 0, f"{command}\n  exit {code}: {err.strip() or out.strip()}"
            for name in written_files(command, tmp_path, out):
                assert (tmp_path / name).is_file(), f"{command}\n  did not write {name}"
            assert_output_shown(command, out)
            if command.argv[0] == "upload":
                uploaded = tmp_path / command.argv[1]
            elif "--upload" in command.argv:
                uploaded = tmp_path / output_of(command.argv)
            elif command.argv[0] == "download":
                assert uploaded is not None, f"{command}\n  downloads before any upload"
                _assert_holds(tmp_path / output_of(command.argv), uploaded, command)


def _assert_holds(downloaded: Path, uploaded: Path, command: Command) -> None:
    """The download is the mission uploaded before it. (The test vehicle is a GENERIC
    autopilot: it keeps the home item the ArduPilot dialect sends as seq 0.)"""
    sent, got = read_mission(uploaded).items, read_mission(downloaded).items
    if sent and len(got) == len(sent) + 1 and read_mission(uploaded).firmware == "ardupilot":
        got = got[1:]
    assert len(got) == len(sent), f"{command}\n  {len(got)} items back, {len(sent)} sent"
    assert all(a.same_as(b) for a, b in zip(sent, got)), f"{command}\n  items differ"


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_every_option_a_synopsis_shows_exists() -> None:
    parsers = subparsers()
    checked = 0
    for doc in DOC_FILES:
        for lang, first, body in blocks(doc.read_text()):
            if lang:
                continue
            current: str | None = None
            for k, raw in enumerate(body.splitlines()):
                words = raw.split()
                if len(words) > 1 and words[0] == "mavplan":
                    current = words[1]
                    assert current in parsers, f"{doc.name}:{first + k}: no command {current}"
                elif not raw.startswith(" "):
                    current = None  # not a synopsis (or its continuation) line
                if current is None:
                    continue
                known = set(parsers[current]._option_string_actions)
                for option in re.findall(r"(?<![\w-])--?[a-zA-Z][\w-]*", raw):
                    assert option in known, f"{doc.name}:{first + k}: mavplan {current} {option}"
                    checked += 1
    assert checked > 20  # README's and docs/upload.md's synopses were read


# Expected figures in missions/*/README.md.

FIGURE = re.compile(
    r"(~?)(\d[\d,]*(?:\.\d+)?)\s*(sweeps|items|km|photos)\b"
    r"|(ground coverage|free-space coverage|attainable)\s+(~?)(\d\.\d+)"
)
# The survey figure (``mavplan`` block key) each named ratio of an Expected line is.
RATIOS = {"ground coverage": "ground_coverage", "free-space coverage": "free_space_coverage",
          "attainable": "attainable"}  # fmt: skip


def figures(text: str) -> dict[str, tuple[float, bool, int]]:
    """``{"sweeps": (13, approximate?, decimals), …}`` of a figure list."""
    found = {}
    for m in FIGURE.finditer(text):
        tilde, number, unit = (m.group(1), m.group(2), m.group(3)) if m.group(3) else (
            m.group(5), m.group(6), m.group(4))  # fmt: skip
        decimals = len(number.partition(".")[2])
        found[unit] = (float(number.replace(",", "")), tilde == "~", decimals)
    return found


def expectations(readme: Path) -> list[tuple[Command, list[str], dict]]:
    """(plan command, extra options, figures) for each ``Expected …`` of a mission's README."""
    text = readme.read_text()
    plans = [c for c in mavplan_commands(readme) if c.argv[0] == "plan"]
    out = []
    for m in re.finditer(r"^Expected[^:\n]*:(.*?)(?:\n\n|\Z)", text, re.S | re.M):
        line = text.count("\n", 0, m.start()) + 1
        command = [c for c in plans if c.line < line][-1]
        paragraph = " ".join(m.group(1).split())
        main_part, _, rest = paragraph.partition("(")
        out.append((command, [], figures(main_part)))
        for extra in re.findall(r"\(([^()]*)\)", "(" + rest if rest else ""):
            options = [w for code in re.findall(r"`([^`]*)`", extra) for w in shlex.split(code)]
            if not options:
                continue
            numbers = figures(extra.partition(":")[2]) if ":" in extra else {}
            if not numbers and "same as" in extra:
                numbers = figures(main_part)
            out.append((command, options, numbers))
    return out


def _actual(info: dict, unit: str) -> float:
    if unit == "km":
        return info["path_length_m"] / 1000
    if unit in RATIOS:
        return info["survey"][RATIOS[unit]]
    return info[unit]


MISSION_READMES = sorted((ROOT / "missions").glob("*/README.md"))


@pytest.mark.parametrize("readme", MISSION_READMES, ids=lambda p: p.parent.name)
def test_expected_figures_in_mission_readmes_hold(readme: Path, tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cases = expectations(readme)
    assert cases and all(numbers for _, _, numbers in cases), "no Expected figures found"
    for command, extra, numbers in cases:
        argv = localised(command.argv, None)
        out = output_of(tuple(argv))
        code, _, err = run_cli([*argv, *extra, "--quiet"])
        assert code == 0, f"{command} {' '.join(extra)}: {err}"
        code, text, err = run_cli(["info", out, "--json"])
        assert code == 0, err
        info = json.loads(text)
        for unit, (want, approximate, decimals) in numbers.items():
            got = _actual(info, unit)
            if approximate:
                ok = abs(got - want) <= max(0.02 * abs(want), 0.5 * 10**-decimals)
            else:
                ok = round(got, decimals) == want if decimals else got == want
            assert ok, f"{readme.relative_to(ROOT)} {' '.join(extra)}: {unit} {got} != {want}"


# CLI reference and help.


def cli_reference() -> str:
    """Markdown reference of every subcommand and option, from the parser itself (usage lines
    wrapped at 100 columns whatever the terminal)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("COLUMNS", "100")
        return _cli_reference()


def _cli_reference() -> str:
    parser = build_parser()
    lines = ["## `mavplan`", "", "```", parser.format_usage().strip(), "```", "",
             "| subcommand | what |", "|---|---|"]  # fmt: skip
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    lines += [f"| [`{c.dest}`](#mavplan-{c.dest}) | {c.help} |" for c in action._choices_actions]
    lines.append("")
    lines += _examples(parser)
    for name, sub in subparsers().items():
        lines += [f"## `mavplan {name}`", "", (sub.description or "").replace("\n", " "), "",
                  "```", sub.format_usage().strip(), "```", ""]  # fmt: skip
        for group in sub._action_groups:
            actions = [a for a in group._group_actions if not isinstance(a, argparse._HelpAction)]
            if not actions:
                continue
            lines += [f"**{group.title}**", "", "| option | default | what |", "|---|---|---|"]
            for a in actions:
                usage = option_synopsis(a) if a.option_strings else a.metavar or a.dest
                if len(a.option_strings) > 1:
                    usage = f"{a.option_strings[0]}, {usage}"
                quiet = a.default is None or a.default is False or a.required
                default = "" if quiet else f"`{a.default}`"
                what = a.help or ""
                if default and re.search(r"\[[^]]*\]$", what):
                    what = what[: what.rindex("[")].strip()  # the default has its column
                what = ("required; " if a.required else "") + what
                cells = [f"`{usage}`", default, what]
                lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
            lines.append("")
        lines += _examples(sub)
    return "\n".join(lines).rstrip() + "\n"


def _examples(parser: argparse.ArgumentParser) -> list[str]:
    epilog = (parser.epilog or "").splitlines()
    body = [line[2:] for line in epilog[1:]]
    return [epilog[0].capitalize(), "", "```sh", *body, "```", ""]


def test_cli_reference_is_generated_from_the_parser() -> None:
    text = (ROOT / "docs/cli.md").read_text()
    assert CLI_BEGIN in text and CLI_END in text
    generated = text.split(CLI_BEGIN)[1].split(CLI_END)[0].strip() + "\n"
    assert generated == cli_reference(), "docs/cli.md is stale: run python tests/test_docs.py"
    parsers = subparsers()
    for name, sub in parsers.items():  # belt and braces: every option is named there
        for option, action in sub._option_string_actions.items():
            if isinstance(action, argparse._HelpAction):
                continue
            assert f"{option}" in generated, f"mavplan {name} {option} missing from docs/cli.md"


@pytest.mark.parametrize("command", [[], *[[name] for name in subparsers()]],
                         ids=lambda c: " ".join(["mavplan", *c]))  # fmt: skip
def test_help_fits_one_screen_and_shows_an_example(command, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "100")
    monkeypatch.setenv("LINES", "40")
    code, out, _ = run_cli([*command, "--help"])
    lines = out.rstrip("\n").splitlines()
    assert code == 0
    assert len(lines) <= 40, f"{len(lines)} lines"
    assert max(len(line) for line in lines) <= 100
    start = next(k for k, line in enumerate(lines) if line in ("example:", "examples:"))
    assert lines[start + 1].startswith("  mavplan ")


def write_cli_reference() -> None:
    path = ROOT / "docs/cli.md"
    text = path.read_text()
    head, _, tail = text.partition(CLI_BEGIN)
    tail = tail.partition(CLI_END)[2]
    path.write_text(f"{head}{CLI_BEGIN}\n\n{cli_reference()}\n{CLI_END}{tail}")


if __name__ == "__main__":
    write_cli_reference()
    print(f"wrote {ROOT / 'docs/cli.md'}", file=sys.stderr)
