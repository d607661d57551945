"""The README's commands table is the CLI: every command has a row, and the options of each row are
exactly the options its ``--help`` lists."""
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mbs.cli import app

README = Path(__file__).resolve().parents[1] / "README.md"
_OPTION_LINE = re.compile(r"^  ((?:-\w, )?--[a-z0-9-]+(?: <\w+>)?(?: / --[a-z0-9-]+)?)")


def readme_rows() -> dict[str, set[str]]:
    """``{command: options}`` from the table under '## Commands' (the first backquoted words name it)."""
    text = README.read_text()
    table = text[text.index("## Commands"):].split("\n\n")[2]
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        words = re.match(r"`gearbox ([a-z-]+(?: (?:list|clear))?)", cells[0])
        assert words, line
        rows[words.group(1)] = set(re.findall(r"--[a-z0-9-]+", cells[2]))
    return rows


def help_options(command: str) -> set[str]:
    r = CliRunner().invoke(app, command.split() + ["--help"], terminal_width=200)
    assert r.exit_code == 0, r.output
    opts = set()
    for line in r.output.splitlines():
        m = _OPTION_LINE.match(line)
        if m:
            opts |= set(re.findall(r"--[a-z0-9-]+", m.group(1)))
    return opts - {"--help"}


def cli_commands() -> list[str]:
    r = CliRunner().invoke(app, ["--help"], terminal_width=200)
    names = re.findall(r"^  ([a-z][a-z-]+)\s", r.output.split("Commands:")[1], re.M)
    out = []
    for n in names:
        sub = CliRunner().invoke(app, [n, "--help"], terminal_width=200).output
        subs = re.findall(r"^  ([a-z][a-z-]+)\s", sub.split("Commands:")[1], re.M) if "Commands:" in sub else []
        out += [f"{n} {s}" for s in subs] or [n]
    return out


def test_every_command_has_a_row():
    assert sorted(readme_rows()) == sorted(cli_commands())


@pytest.mark.parametrize("command", sorted(readme_rows()))
def test_readme_options_match_help(command):
    assert readme_rows()[command] == help_options(command), command


def test_global_option_is_documented():
    assert "--threads" in help_options("") and "gearbox --threads N" in README.read_text()
