"""Every citation of the theory in the code and the docs resolves to an anchor of docs/theory.md.

docs/theory.md marks each equation with ``<a id="eq-N"></a>`` (N the paper's
equation number) and each named section with ``<a id="name"></a>``. The
citations recognized, in the docstrings, comments and other string literals of
``gjmctl``, ``tests`` and ``benchmarks`` and in the Markdown of ``docs`` and
README:

* equation numbers in parentheses, alone or in groups: ``eq. (18)``,
  ``eqs. (47)–(50)`` (a range), ``(5)(6)``, ``(18)/(38)``, ``(45) and (46)``.
  A parenthesized number right after a word character (``np.eye(3)``,
  ``s(1)``) is code, not a citation;
* sections: ``§damping-margin`` (the anchor's name) or ``§3`` (anchor
  ``sec-3``), and links ``docs/theory.md#name`` / ``theory.md#name`` (inside
  theory.md itself also ``](#name)``);
* assumptions ``(A3)`` / ``assumption A3`` (anchor ``a3``) and ``Theorem 1``
  (anchor ``theorem-1``).

The same files (and the bundled scenarios) must not cite the paper's restatement
kept outside this repository (:data:`METHOD_FILE`), a file users of this
repository do not have, nor issue numbers.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
THEORY = ROOT / "docs" / "theory.md"
THIS_FILE = Path(__file__).resolve()
#: Fewest citations with an "eq."/"law"/"equation" keyword the package must hold: the
#: scan cannot pass by finding nothing.
MIN_PACKAGE_EQUATION_CITATIONS = 50

ANCHOR = re.compile(r'<a id="([^"]+)"></a>')
_NUMBER = r"\(\d{1,2}\)"  # the paper has 50 equations; (600) is a value
_JOINER = r"\s*(?:–|—|-|/|,|and|or)?\s*"
#: Not right after a letter, digit or combining mark (``θ̇(0)`` is a value, not a citation).
EQUATION_GROUP = re.compile(rf"(?<![\w\u0300-\u036f]){_NUMBER}(?:{_JOINER}{_NUMBER})*(?!\w)")
_RANGE = re.compile(r"[–—-]")
#: What makes an equation group a citation beyond doubt: a keyword right before it.
KEYWORD_BEFORE = re.compile(r"\b(?:eqs?\.|[Ee]quations?|[Ll]aws?)\s*$")
SECTION = re.compile(r"§(\d+|[a-z][a-z0-9]*(?:-[a-z0-9]+)*)?")
LINK = re.compile(r"\btheory\.md#([A-Za-z0-9_-]+)")
LOCAL_LINK = re.compile(r"\]\(#([A-Za-z0-9_-]+)\)")
ASSUMPTION = re.compile(r"\(A(\d+)\)|\bassumptions? A(\d+)\b")
THEOREM = re.compile(r"\bTheorem (\d+)\b")
METHOD_FILE = re.compile(r"method\.md")
ISSUE_NUMBER = re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE)


class Citation(NamedTuple):
    """One reference to docs/theory.md found in a text."""

    anchor: str
    """The anchor it needs (``eq-18``, ``damping-margin``, …); ``""`` if unparseable."""
    text: str
    """The citation as written."""
    keyword: bool
    """Whether an equation citation is introduced by eq./eqs./equation/law."""


def equation_numbers(group: str) -> list[int]:
    """The equation numbers of a group such as ``(47)–(50)`` or ``(5)(6)``."""
    numbers: list[int] = []
    position = 0
    for match in re.finditer(r"\((\d+)\)", group):
        number = int(match.group(1))
        if numbers and _RANGE.search(group[position : match.start()]):
            numbers.extend(range(numbers[-1] + 1, number + 1))
        else:
            numbers.append(number)
        position = match.end()
    return numbers


def citations(text: str, local: bool = False) -> Iterator[Citation]:
    """Every citation of the theory in ``text`` (``local``: also ``](#name)`` links)."""
    for match in EQUATION_GROUP.finditer(text):
        keyword = bool(KEYWORD_BEFORE.search(text[max(0, match.start() - 20) : match.start()]))
        for number in equation_numbers(match.group()):
            yield Citation(f"eq-{number}", match.group(), keyword)
    for match in SECTION.finditer(text):
        label = match.group(1)
        anchor = "" if label is None else f"sec-{label}" if label.isdigit() else label
        yield Citation(anchor, match.group(), False)
    for pattern in (LINK, LOCAL_LINK) if local else (LINK,):
        for match in pattern.finditer(text):
            yield Citation(match.group(1), match.group(), False)
    for match in ASSUMPTION.finditer(text):
        yield Citation(f"a{match.group(1) or match.group(2)}", match.group(), False)
    for match in THEOREM.finditer(text):
        yield Citation(f"theorem-{match.group(1)}", match.group(), False)


def python_texts(path: Path) -> Iterator[tuple[int, str]]:
    """(line, text) of every string literal (docstrings included) and comment in ``path``."""
    source = path.read_text(encoding="utf-8")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.lineno, node.value
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:
            yield token.start[0], token.string


def _python_files(*folders: str) -> list[Path]:
    return sorted(
        path
        for folder in folders
        for path in (ROOT / folder).rglob("*.py")
        if path.resolve() != THIS_FILE and "fixtures" not in path.relative_to(ROOT).parts
    )


def _markdown_files() -> list[Path]:
    return sorted([*(ROOT / "docs").rglob("*.md"), *ROOT.glob("*.md")])


PACKAGE_FILES = _python_files("gjmctl")
PYTHON_FILES = _python_files("gjmctl", "tests", "benchmarks")
MARKDOWN_FILES = _markdown_files()
SCENARIO_FILES = sorted((ROOT / "scenarios").glob("*.toml"))


def _found(paths: list[Path]) -> Iterator[tuple[str, Citation]]:
    """(where, citation) over ``paths``: Python literals and comments, whole Markdown files."""
    for path in paths:
        name = str(path.relative_to(ROOT))
        if path.suffix == ".py":
            for line, text in python_texts(path):
                for citation in citations(text):
                    yield f"{name}:{line}", citation
        else:
            for citation in citations(path.read_text(encoding="utf-8"), local=path == THEORY):
                yield name, citation


def _anchors() -> list[str]:
    return ANCHOR.findall(THEORY.read_text(encoding="utf-8"))


@pytest.mark.parametrize(
    ("text", "anchors"),
    [
        ("eqs. (47)–(50)", ["eq-47", "eq-48", "eq-49", "eq-50"]),
        ("eq. (18)", ["eq-18"]),
        ("the updates (9)(15) of", ["eq-9", "eq-15"]),
        ("law (18)/(38), and (45) and (46)", ["eq-18", "eq-38", "eq-45", "eq-46"]),
        ("(41)-(43), then (5), (6)", ["eq-41", "eq-42", "eq-43", "eq-5", "eq-6"]),
        ("np.eye(3), s(1), ds/du(1), τ(0), θ̇(0), ‖e_L(0)‖ and K_L (600)", []),
        ("see §damping-margin.", ["damping-margin"]),
        ("§3, then docs/theory.md#eq-18", ["sec-3", "eq-18"]),
        ("gravity is zero (A3); assumption A2; Theorem 1", ["a3", "a2", "theorem-1"]),
        ("a stray § sign", [""]),
    ],
)
def test_the_citation_parser(text: str, anchors: list[str]) -> None:
    assert [citation.anchor for citation in citations(text)] == anchors


def test_the_keyword_marks_a_citation() -> None:
    assert [c.keyword for c in citations("eq. (4), eqs. (5)(6), law (38) and W (22)")] == [
        True,
        True,
        True,
        True,
        False,
    ]


def test_theory_anchors_are_unique_and_cover_the_equations() -> None:
    anchors = _anchors()
    duplicates = sorted({anchor for anchor in anchors if anchors.count(anchor) > 1})
    assert not duplicates, f"anchors defined twice in docs/theory.md: {duplicates}"
    missing = [n for n in range(1, 51) if f"eq-{n}" not in anchors]
    assert not missing, f"equations without an anchor in docs/theory.md: {missing}"


def test_every_citation_resolves_in_the_theory() -> None:
    anchors = set(_anchors())
    unresolved = [
        f"{where}: {citation.text!r} needs anchor {citation.anchor!r}"
        if citation.anchor
        else f"{where}: {citation.text!r} is a section sign without a section name"
        for where, citation in _found(PYTHON_FILES + MARKDOWN_FILES + SCENARIO_FILES)
        if citation.anchor not in anchors
    ]
    assert not unresolved, "\n".join(unresolved)


def test_the_package_cites_equations() -> None:
    keyed = [citation for _, citation in _found(PACKAGE_FILES) if citation.keyword]
    assert len(keyed) >= MIN_PACKAGE_EQUATION_CITATIONS, (
        f"only {len(keyed)} eq./law citations found in gjmctl/: the scan is broken"
    )


def _offending_lines(pattern: re.Pattern[str]) -> list[str]:
    paths = PYTHON_FILES + MARKDOWN_FILES + SCENARIO_FILES
    return [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in paths
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if pattern.search(line)
    ]


def test_nothing_cites_the_outside_restatement() -> None:
    offending = _offending_lines(METHOD_FILE)
    assert not offending, "cite docs/theory.md instead:\n" + "\n".join(offending)


def test_nothing_cites_issue_numbers() -> None:
    offending = _offending_lines(ISSUE_NUMBER)
    assert not offending, "say what is meant instead of an issue number:\n" + "\n".join(offending)
