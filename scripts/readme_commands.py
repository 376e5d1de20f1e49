"""The shell commands the README and docs/*.md tell a user to type, one a line, as written there.

`install`: every `pip install ...` (in a code span or block; a line joined by `&&` gives its pip
part); `completion`: the bash completion line (docs/usage.md). CI runs each in a fresh virtual environment
and home directory (`.ci/run`), and `tests/test_readme.py` checks them quickly (pip's
`--dry-run`, the completion line under a fresh HOME).

    python scripts/readme_commands.py install|completion
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_CODE = re.compile(r"```[a-z]*\n(.*?)```|`([^`\n]+)`", re.S)


def _code(text: str) -> list[str]:
    """Every line of code in Markdown text: of fenced blocks and of inline spans."""
    lines = []
    for block, span in _CODE.findall(text):
        lines += block.splitlines() if block else [span]
    return lines


def install_commands() -> list[str]:
    """Every `pip install ...` the documents give, as written (the pip part of a `&&` chain)."""
    found = []
    for document in DOCUMENTS:
        for line in _code(document.read_text(encoding="utf-8")):
            for part in line.split("&&"):
                part = part.split("#", 1)[0].strip()
                if part.startswith("pip install") and part not in found:
                    found.append(part)
    return found


def completion_commands() -> list[str]:
    """The bash completion line the documents give, as written."""
    found = []
    for document in DOCUMENTS:
        for line in _code(document.read_text(encoding="utf-8")):
            if "--print-completion bash" in line and ">" in line and line.strip() not in found:
                found.append(line.strip())
    return found


def main() -> None:
    kinds = {"install": install_commands, "completion": completion_commands}
    if len(sys.argv) != 2 or sys.argv[1] not in kinds:
        sys.exit(f"usage: {sys.argv[0]} {'|'.join(kinds)}")
    for command in kinds[sys.argv[1]]():
        print(command)


if __name__ == "__main__":
    main()
