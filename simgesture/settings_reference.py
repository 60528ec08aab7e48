"""Every setting a user can change, in one reference generated from the dataclasses that hold
them (``docs/settings.md``; a test keeps the two equal).

Each setting's description is its field's comment in the source (on its line, or the lines
just above it), so the reference cannot drift from the code: a field without one is an error.
Regenerate with ``python -m simgesture.settings_reference > docs/settings.md``.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import inspect
import sys
import textwrap
from dataclasses import dataclass
from typing import Any

from simgesture.missions.recognizers import RecognizerSpec
from simgesture.missions.scenario import MissionSpec, OperatorSpec, SuccessSpec
from simgesture.missions.scoring import ScoreSettings
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.recognition.model.config import NAMED_CONFIGS, BaselineConfig, ModelConfig
from simgesture.recognition.training.enrolment import EnrolSettings
from simgesture.recognition.training.fit import TrainSettings
from simgesture.teleop.commander import CommanderSettings


@dataclass(frozen=True)
class Section:
    """One dataclass of settings, and where a user sets them."""

    title: str
    where: str
    settings: type


SECTIONS = (
    Section(
        "Scenario `[recognizer]`",
        "a scenario file's `[recognizer]` table; `run --recognizer`, `--rule` and a study's "
        "`--conditions` override `kind` and `rule`",
        RecognizerSpec,
    ),
    Section("Scenario `[operator]`", "a scenario file's `[operator]` table", OperatorSpec),
    Section("Scenario `[mission]`", "a scenario file's `[mission]` table", MissionSpec),
    Section("Scenario `[success]`", "a scenario file's `[success]` table", SuccessSpec),
    Section(
        "Scenario `[commander]`",
        "a scenario file's `[commander]` table (`policy` is the file's top-level `policy`)",
        CommanderSettings,
    ),
    Section(
        "The score",
        "how a run's log is judged: `simgesture rescore --credit-s` re-judges stored runs",
        ScoreSettings,
    ),
    Section(
        "Decision rules",
        "the rules' defaults; a scenario's `[recognizer]` sets most of them, and a calibrated "
        "checkpoint brings its own margins (`simgesture operating-points`)",
        DecisionSettings,
    ),
    Section(
        "The deep model",
        "`simgesture train --config compact|paper` (the named configs below), `--fusion`, "
        "`--null-class`, `--device-dropout`",
        ModelConfig,
    ),
    Section("The linear baseline", "`simgesture train --config baseline`", BaselineConfig),
    Section(
        "Windows",
        "`simgesture train`, `ablate`, `curve`: `--window`, `--step`, `--label-coverage`",
        WindowSettings,
    ),
    Section(
        "Training",
        "`simgesture train`, `ablate`, `curve`: `--schedule` (its defaults), `--epochs`, "
        "`--patience`, `--batch-size`, `--lr`, `--seed`, `--device`",
        TrainSettings,
    ),
    Section(
        "Enrolment",
        "how `run --enrol`, `train --enrol K` and `enrol` adapt a model to a person",
        EnrolSettings,
    ),
)


def field_notes(settings: type) -> dict[str, str]:
    """Each field's comment in ``settings``' source: on the field's line, else the comment
    lines just above it."""
    source = textwrap.dedent(inspect.getsource(settings))
    lines = source.splitlines()
    notes = {}
    for node in ast.parse(source).body[0].body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        line = lines[node.end_lineno - 1]
        comment = _comment(line)
        if not comment:
            above = []
            row = node.lineno - 2
            while row >= 0 and lines[row].strip().startswith("#"):
                above.insert(0, lines[row].strip().lstrip("#").strip())
                row -= 1
            comment = " ".join(above)
        notes[node.target.id] = comment
    return notes


def _comment(line: str) -> str:
    """The ``# comment`` ending a line of code, outside any string."""
    tokens = [t for t in _tokens(line) if t.startswith("#")]
    return tokens[-1].lstrip("#").strip() if tokens else ""


def _tokens(line: str) -> list[str]:
    import io
    import tokenize

    try:
        return [t.string for t in tokenize.generate_tokens(io.StringIO(line).readline)]
    except (tokenize.TokenError, IndentationError):
        return []


def _default(field: dataclasses.Field) -> str:
    if field.default is not dataclasses.MISSING:
        value: Any = field.default
    elif field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
    else:
        return "(required)"
    if isinstance(value, enum.Enum):
        value = value.value
    if dataclasses.is_dataclass(value):  # a parsed spelling (a recogniser choice) shows as one
        return f"`{value}`"
    return f"`{value!r}`"


def section_table(section: Section) -> list[str]:
    notes = field_notes(section.settings)
    rows = [
        f"## {section.title}",
        "",
        f"Set in: {section.where}. (`{section.settings.__module__}.{section.settings.__name__}`)",
        "",
        "| setting | type | default | what it does |",
        "|---|---|---|---|",
    ]
    for field in dataclasses.fields(section.settings):
        if not notes.get(field.name):
            raise ValueError(
                f"{section.settings.__name__}.{field.name}: no comment in the source to "
                "describe it in the settings reference"
            )
        kind = str(field.type).replace("|", "or")
        note = notes[field.name].replace("|", "\\|")  # a | would end the table's cell
        rows.append(f"| `{field.name}` | `{kind}` | {_default(field)} | {note} |")
    return rows


def named_configs() -> list[str]:
    """What each named config changes from ``ModelConfig()``."""
    default = ModelConfig()
    rows = [
        "## Named configs",
        "",
        "| `--config` | differs from the defaults above |",
        "|---|---|",
    ]
    for name, config in NAMED_CONFIGS.items():
        changed = [
            f"`{f.name} = {getattr(config, f.name)!r}`"
            for f in dataclasses.fields(config)
            if getattr(config, f.name) != getattr(default, f.name)
        ]
        rows.append(f"| `{name}` | {', '.join(changed) or 'nothing: it is the default'} |")
    return rows


def reference() -> str:
    lines = [
        "# Settings",
        "",
        "Every setting a user can change, where it is set, its default and what it does. "
        "Generated from the code (`python -m simgesture.settings_reference > "
        "docs/settings.md`); a test fails when the two differ.",
        "",
    ]
    for section in SECTIONS:
        lines += [*section_table(section), ""]
        if section.settings is ModelConfig:
            lines += [*named_configs(), ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.stdout.write(reference())
