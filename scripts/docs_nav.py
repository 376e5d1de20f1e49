"""MkDocs hook: the site's navigation, the pages in reading order and then every other page of docs/.

A page added to docs/ appears in the navigation without an edit here (after the listed ones,
by file name); `tests/test_docs.py` checks that every docs/*.md is in it.
"""

from __future__ import annotations

from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"
# reading order: what a newcomer needs first, the reference last
ORDER = [
    "index.md",
    "usage.md",
    "cli.md",
    "experiments.md",
    "contact.md",
    "sweeps.md",
    "cluster.md",
    "identification.md",
    "logs.md",
    "arm.md",
    "mechanisms.md",
    "engine-equivalence.md",
    "interaction.md",
    "robots.md",
    "python-api.md",
    "model.md",
    "architecture.md",
    "development.md",
    "reference.md",
]


def pages(docs: Path = DOCS) -> list[str]:
    """Every Markdown page of `docs`: the ORDER ones there are, then the rest by name."""
    present = sorted(p.name for p in docs.glob("*.md"))
    return [name for name in ORDER if name in present] + [name for name in present if name not in ORDER]


def on_config(config):
    """Set the navigation (MkDocs calls this once, before the build)."""
    config["nav"] = pages(Path(config["docs_dir"]))
    return config
