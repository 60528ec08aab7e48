"""One place lists every setting a user can change: docs/settings.md is generated from the
dataclasses, every field must say what it does, and the default model is the default config."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import pytest

from simgesture.recognition.model.config import NAMED_CONFIGS, ModelConfig, named_config
from simgesture.settings_reference import SECTIONS, Section, field_notes, reference, section_table

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_the_settings_page_is_the_code_s() -> None:
    assert (DOCS / "settings.md").read_text() == reference(), (
        "docs/settings.md is stale: python -m simgesture.settings_reference > docs/settings.md"
    )


def test_every_field_of_every_section_is_listed_with_its_default() -> None:
    text = reference()
    for section in SECTIONS:
        for field in dataclasses.fields(section.settings):
            assert f"| `{field.name}` |" in text, f"{section.title}: {field.name}"
    assert "| `land_after_s` | `float` | `10.0` |" in text
    assert "| `min_margin` | `float` | `2.0` |" in text  # DecisionSettings' own


@dataclass(frozen=True)
class _Undocumented:
    speed: float = 1.0  # m/s
    height: float = 2.0


def test_a_setting_without_a_description_is_an_error_naming_it() -> None:
    assert field_notes(_Undocumented) == {"speed": "m/s", "height": ""}
    with pytest.raises(ValueError, match=r"_Undocumented\.height: no comment"):
        section_table(Section("t", "nowhere", _Undocumented))


def test_the_default_model_config_is_the_default_named_config() -> None:
    assert ModelConfig() == NAMED_CONFIGS["compact"] == named_config("compact")
    assert ModelConfig().null_class and not NAMED_CONFIGS["paper"].null_class


def test_a_checkpoint_from_before_the_null_class_has_none() -> None:
    stored = {k: v for k, v in ModelConfig().to_dict().items() if k != "null_class"}
    assert ModelConfig.from_dict(stored).null_class is False
    assert ModelConfig.from_dict(ModelConfig().to_dict()).null_class is True
