"""The sidecar of an exported graph (``<model>.onnx.json``): what it holds, where it lives, and
the graph's own copy of what its inputs and outputs mean, shared by the export and the runtime."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from simgesture.recognition.model.checkpoint import Recognizer

SIDECAR_FORMAT = "simgesture-onnx/1"
PRESENT_INPUT = "present"
OPSET = 18


def sidecar_path(model_path: str | Path) -> Path:
    """Where the sidecar of ``model_path`` lives: beside it, ``.json`` appended."""
    model_path = Path(model_path)
    return model_path.with_name(model_path.name + ".json")


GRAPH_META_KEY = "simgesture"  # the graph's own copy of what its outputs mean


def graph_meaning(document: dict[str, Any]) -> dict[str, Any]:
    """The part of a sidecar that says what the graph's inputs and outputs mean; the graph
    carries it too, so an edited sidecar cannot pass for its graph's."""
    keys = ("classes", "null_class", "streams", "present_input", "outputs", "window", "kind")
    return {key: document[key] for key in keys}


def graph_digest(path: str | Path) -> str:
    """The SHA-256 of an ONNX graph's file: its sidecar holds it, so a sidecar cannot be paired
    with another graph unnoticed."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sidecar_document(
    recognizer: Recognizer, outputs: tuple[str, ...], model_file: str, source: str
) -> dict[str, Any]:
    window = recognizer.window
    return {
        "format": SIDECAR_FORMAT,
        "model": model_file,
        "source_checkpoint": source,
        "kind": recognizer.kind,
        "config": recognizer.config.to_dict(),
        "classes": list(recognizer.classes),
        "null_class": recognizer.has_null,
        "streams": [
            {"id": s.stream_id, "channels": s.channels, "samples": s.length, "rate_hz": rate}
            for s, rate in zip(recognizer.shapes, recognizer.rates_hz, strict=True)
        ],
        "present_input": PRESENT_INPUT,
        "outputs": list(outputs),
        "window": {
            "length_s": window.length_s,
            "step_s": window.step_s,
            "threshold": window.threshold,
        },
        "info": recognizer.info,
        "opset": OPSET,
    }
