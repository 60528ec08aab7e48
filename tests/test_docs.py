"""The docs say what the code does: the recorded-format examples read, and the gesture page
names every class and the command each one maps to."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from simgesture.streams.recorded import read_dataset, read_manifest
from simgesture.vocabulary import COMMAND_TABLE, Gesture

DOCS = Path(__file__).resolve().parents[1] / "docs"


def blocks(text: str) -> list[tuple[str, str]]:
    """(the paragraph just before, the content) of each fenced block."""
    found = re.finditer(r"(?:^|\n)([^\n]*)\n\n```[a-z]*\n(.*?)```", text, re.S)
    return [(m[1].strip(), m[2]) for m in found]


def test_every_manifest_example_is_a_valid_manifest(tmp_path: Path) -> None:
    text = (DOCS / "recorded-format.md").read_text()
    manifests = [body for _, body in blocks(text) if body.startswith("format = ")]
    assert len(manifests) == 2
    for body in manifests:
        (tmp_path / "dataset.toml").write_text(body)
        read_manifest(tmp_path)
    (tmp_path / "dataset.toml").write_text(manifests[0])
    manifest = read_manifest(tmp_path)
    assert manifest.rate_tolerance == 0.3 and manifest.max_gap_s == 0.5
    assert manifest.device("watch_left").max_gap_s == 1.0


def test_the_smallest_dataset_reads(tmp_path: Path) -> None:
    text = (DOCS / "recorded-format.md").read_text()
    files = {
        before.strip("`"): body
        for before, body in blocks(text)
        if before.startswith("`") and before.endswith("`")
    }
    assert set(files) == {"dataset.toml", "P01/S1/watch.csv", "P01/S1/labels.csv"}
    for name, body in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(body)
    (session,) = read_dataset(tmp_path).sessions
    assert session.streams["watch.acc"].values.shape == (11, 3)
    assert [s.label for s in session.labels] == ["Wave"]


def _rows(text: str) -> list[list[str]]:
    return [
        [cell.strip() for cell in line.strip().strip("|").split("|")]
        for line in text.splitlines()
        if line.startswith("| ")
    ]


def test_the_gesture_table_lists_every_class_by_id() -> None:
    rows = _rows((DOCS / "gestures.md").read_text())
    listed = [(int(r[0]), r[1]) for r in rows if r[0].isdigit()]
    assert listed == [(g.value, g.label) for g in Gesture]


def _names(cell: str) -> list[str]:
    """'Engine Start Left / Right' -> both names; 'Up / Down' -> both."""
    parts = [p.strip().strip("`") for p in cell.split(" / ")]
    prefix = parts[0].rsplit(" ", 1)[0] if " " in parts[0] and parts[0].endswith("Left") else ""
    return [parts[0]] + [f"{prefix} {p}".strip() for p in parts[1:]]


def test_the_command_table_is_the_code_s() -> None:
    rows = [
        r for r in _rows((DOCS / "gestures.md").read_text()) if len(r) == 4 and r[1].startswith("`")
    ]
    quadrotor, not_for_rover = {}, set()
    for gesture_cell, command_cell, _, rover in rows:
        names, commands = _names(gesture_cell), _names(command_cell)
        if len(commands) == 1:  # both sides of an L/R pair, one command
            commands *= len(names)
        for name, command in zip(names, commands, strict=True):
            quadrotor[Gesture.from_label(name)] = command
            if rover.startswith("not applicable"):
                not_for_rover.add(Gesture.from_label(name))
    assert quadrotor == {g: c.value for g, c in COMMAND_TABLE["quadrotor"].items()}
    assert not_for_rover == set(COMMAND_TABLE["quadrotor"]) - set(COMMAND_TABLE["rover"])


FIGURE_DOCS = ("closed-loop.md", "evidence-and-baseline.md", "results.md")
# "Measured at `1a2b3c4` ..." or "History: ... `1a2b3c4` ...": the commit a figure was measured at
PROVENANCE = re.compile(r"(?:Measured|History)\b[^\n]*?`([0-9a-f]{7,40})`")


def sections(text: str) -> list[str]:
    """The text under each heading, up to the next heading."""
    return re.split(r"\n(?=#+ )", text)


# a cell that is a figure: it starts with a number once code spans are dropped ("0.950 ± 0.036",
# "**53/60, 88 %**", "≤ 2.5"), unlike a table of commands ("data: 6 participants", "`--epochs 12`")
FIGURE_CELL = re.compile(r"[*~≈<>≤≥+−-]*\s*\d")


def has_figures(section: str) -> bool:
    """A section holding a table with a measured figure in some cell."""
    body = [row for row in _rows(section) if not set("".join(row)) <= set("-: ")]
    cells = (re.sub(r"`[^`]*`", "", cell).strip() for row in body[1:] for cell in row)
    return any(FIGURE_CELL.match(cell) for cell in cells)


def test_every_table_of_figures_names_the_commit_it_was_measured_at() -> None:
    named = set()
    for doc in FIGURE_DOCS:
        for section in sections((DOCS / doc).read_text()):
            if has_figures(section):
                found = PROVENANCE.findall(section)
                assert found, f"{doc}: {section.splitlines()[0]!r} names no commit"
                named.update(found)
    root = Path(__file__).resolve().parents[1]  # a clone: every commit named is in its history
    for commit in sorted(named):
        known = subprocess.run(
            ["git", "cat-file", "-e", f"{commit}^{{commit}}"], cwd=root, capture_output=True
        )
        assert known.returncode == 0, f"commit {commit} is not in this repository"
