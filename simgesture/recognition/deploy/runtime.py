"""An exported recogniser (``simgesture export``) run through onnxruntime.

``OnnxRecognizer`` reads the ONNX graph and its sidecar and answers like a checkpoint's
``Recognizer`` where missions and replays use one: the same stream ids, classes, window and
operating points, and ``classify`` giving a ``RecognizerOutput``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.deploy.sidecar import (
    GRAPH_META_KEY,
    SIDECAR_FORMAT,
    graph_digest,
    graph_meaning,
    sidecar_path,
)
from simgesture.recognition.model.checkpoint import CheckpointError, present_streams
from simgesture.recognition.model.encoders import StreamShape
from simgesture.recognition.model.network import RecognizerOutput


def _session(path: Path, threads: int):
    import onnxruntime

    options = onnxruntime.SessionOptions()
    # One window per hop: threads only add hand-over cost at batch 1.
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    try:
        return onnxruntime.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as error:  # onnxruntime raises its own kinds for a bad file
        raise CheckpointError(f"{path}: not a readable ONNX model ({error})") from None


def _read_sidecar(path: Path) -> dict[str, Any]:
    sidecar = sidecar_path(path)
    if not sidecar.is_file():
        raise CheckpointError(
            f"{path}: its sidecar {sidecar.name} is missing (simgesture export writes both)"
        )
    try:
        document = json.loads(sidecar.read_text())
    except (OSError, ValueError) as error:
        raise CheckpointError(f"{sidecar}: not readable JSON ({error})") from None
    if not isinstance(document, dict) or document.get("format") != SIDECAR_FORMAT:
        raise CheckpointError(f"{sidecar}: not a {SIDECAR_FORMAT} sidecar")
    return document


def _check_pairing(path: Path, document: dict[str, Any], session: Any) -> None:
    """Refuse a sidecar that is not its graph's: another graph's hash, other output widths, or
    a meaning (classes, streams, rates, window) other than the one the graph carries."""
    sidecar = sidecar_path(path)
    digest = document.get("graph_sha256")
    if digest is not None and digest != graph_digest(path):
        raise CheckpointError(
            f"{sidecar}: written for another graph than {path.name} (graph_sha256 differs); "
            "export the checkpoint again"
        )
    widths = {o.name: o.shape for o in session.get_outputs()}
    scores = widths.get("scores")
    if scores is None or scores[-1] != len(document["classes"]):
        raise CheckpointError(
            f"{sidecar}: {len(document['classes'])} classes, but the graph's scores are "
            f"{scores} wide; export the checkpoint again"
        )
    carried = session.get_modelmeta().custom_metadata_map.get(GRAPH_META_KEY)
    if carried is None:
        return  # exported before graphs carried their meaning: the checks above stand
    meaning = json.loads(carried)
    edited = [k for k, v in graph_meaning(document).items() if meaning.get(k) != v]
    if edited:
        raise CheckpointError(
            f"{sidecar}: its {', '.join(edited)} differ from what the graph {path.name} was "
            "exported with (an edited sidecar?); export the checkpoint again"
        )


@dataclass
class OnnxRecognizer:
    """An ONNX graph and the sidecar that makes its inputs and outputs meaningful."""

    session: Any  # onnxruntime.InferenceSession
    shapes: list[StreamShape]
    rates_hz: list[float]
    classes: list[str]
    window: WindowSettings
    has_null: bool
    kind: str
    outputs: list[str]
    present_input: str
    info: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path, threads: int = 1) -> OnnxRecognizer:
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"ONNX model not found: {path}")
        document = _read_sidecar(path)
        session = _session(path, threads)
        try:
            shapes = [
                StreamShape(s["id"], int(s["channels"]), int(s["samples"]))
                for s in document["streams"]
            ]
            recognizer = cls(
                session,
                shapes,
                [float(s["rate_hz"]) for s in document["streams"]],
                list(document["classes"]),
                WindowSettings(**document["window"]),
                bool(document["null_class"]),
                str(document["kind"]),
                list(document["outputs"]),
                str(document["present_input"]),
                dict(document.get("info") or {}),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise CheckpointError(f"{sidecar_path(path)}: damaged sidecar ({error})") from None
        graph_inputs = [i.name for i in session.get_inputs()]
        expected = [*recognizer.stream_ids, recognizer.present_input]
        if graph_inputs != expected:
            raise CheckpointError(
                f"{path}: the graph's inputs {graph_inputs} are not the sidecar's {expected}"
            )
        _check_pairing(path, document, session)
        return recognizer

    @property
    def stream_ids(self) -> list[str]:
        return [s.stream_id for s in self.shapes]

    def feeds(self, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Raw windows per stream (N, T, C) → the graph's inputs; a stream missing from
        ``inputs`` is fed as zeros and marked absent."""
        windows, present = present_streams(self.shapes, inputs)
        return {**dict(zip(self.stream_ids, windows, strict=True)), self.present_input: present}

    def run(self, feeds: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The graph's outputs by name, for ready-made ``feeds``."""
        return dict(zip(self.outputs, self.session.run(self.outputs, feeds), strict=True))

    def classify(self, inputs: dict[str, np.ndarray], batch_size: int = 256) -> RecognizerOutput:
        """Scores for raw windows, as ``Recognizer.classify`` gives them."""
        count = len(next(iter(inputs.values())))
        parts = [
            self.run(self.feeds({k: v[start : start + batch_size] for k, v in inputs.items()}))
            for start in range(0, count, batch_size)
        ]

        def cat(name: str) -> torch.Tensor | None:
            if name not in self.outputs:
                return None
            return torch.from_numpy(np.concatenate([p[name] for p in parts]))

        return RecognizerOutput(
            cat("scores"), torch.zeros(0), cat("llr"), cat("attention"), cat("null")
        )
