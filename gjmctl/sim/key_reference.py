"""The scenario key reference (``docs/scenarios.md``), made from the typed spec itself.

Every section of :data:`gjmctl.sim.sections.SECTIONS` is a frozen dataclass whose fields are
its keys; each field's type, default and checks are in the dataclass, its meaning and unit in
the docstring under it. :func:`key_reference` writes them as one Markdown table a section, so
the reference cannot drift from what the spec accepts (``tests/test_key_reference.py``
compares the committed file with it). Regenerate it with::

    python -m gjmctl.sim.key_reference > docs/scenarios.md
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import itertools
import re
import sys
import textwrap
from typing import Any

from gjmctl.sim.sections import SECTIONS, TOP_LEVEL

HEADER = """# Scenario keys

A scenario is a TOML file: the top-level keys {top}, then one table per section below. Every
key is checked when the file is read (its type, its range, the words it allows, the keys that
go together), and a mistake names the file, the section and the key. Paths are relative to
the scenario file. `gjmctl run FILE` runs one; the bundled ones are in `scenarios/`.

This page is made from the typed spec (`gjmctl/sim/sections.py`) by
`python -m gjmctl.sim.key_reference > docs/scenarios.md`; a test keeps it equal.
"""


def field_docs(cls: type) -> dict[str, str]:
    """Each field's docstring (the string literal under its annotation), joined to one line."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, after in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant):
                docs[node.target.id] = markdown(" ".join(str(after.value.value).split()))
    return docs


def markdown(text: str) -> str:
    """A docstring's reStructuredText as Markdown: ``x`` and :role:`~a.b` become `x`, `a.b`."""
    text = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def _kind(spec: dataclasses.Field) -> str:
    """The field's type in words, from its annotation and its checks."""
    metadata = spec.metadata
    words = {"float": "number", "int": "whole number", "str": "text", "Any": "number or list"}
    parts = [part for part in str(spec.type).split(" | ") if part != "None"]
    kind = " or ".join(
        "list" if part.startswith("tuple") else words.get(part, part) for part in parts
    )
    if metadata.get("size"):
        kind += f" of {metadata['size']}"
    if metadata.get("positive"):
        kind += ", > 0"
    elif metadata.get("nonnegative"):
        kind += ", ≥ 0"
    if metadata.get("choices"):
        kind = " \\| ".join(f"`{choice}`" for choice in metadata["choices"])
    return kind


def _default(spec: dataclasses.Field) -> str:
    """The default as written in TOML, or "required"."""
    if spec.default is dataclasses.MISSING and spec.default_factory is dataclasses.MISSING:
        return "required"
    value: Any = spec.default if spec.default is not dataclasses.MISSING else spec.default_factory()
    if value is None:
        return "—"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, tuple):
        return f"`{list(value)}`"
    return f"`{value}`"


def key_reference() -> str:
    """The Markdown reference of every section and key (module doc)."""
    parts = [HEADER.format(top=", ".join(f"`{key}`" for key in TOP_LEVEL))]
    for section, cls in SECTIONS.items():
        docs = field_docs(cls)
        summary = markdown(" ".join((inspect.getdoc(cls) or "").split()))
        parts.append(f"\n## [{section}]\n\n{summary}\n\n| key | value | default | meaning |")
        parts.append("|---|---|---|---|")
        for spec in dataclasses.fields(cls):
            meaning = docs.get(spec.name, spec.metadata.get("doc", "")).replace("|", "\\|")
            parts.append(f"| `{spec.name}` | {_kind(spec)} | {_default(spec)} | {meaning} |")
    return "\n".join(parts) + "\n"


if __name__ == "__main__":
    sys.stdout.write(key_reference())
