"""``simgesture export``: a trained recogniser as one ONNX graph and a JSON sidecar.

The graph holds the whole recogniser, normalisation included. Its inputs are one raw window
per stream, ``(batch, samples, channels)`` and named by stream id, and ``present``, the
``(batch, streams)`` mask of the streams that are there (an absent stream may be fed as zeros).
Its outputs are ``scores`` (the fused gesture scores), then, where the model has them,
``null`` (the fused Null score), ``llr`` (per-stream log-likelihood ratios, LLR fusion) and
``attention`` (the weights across streams, attention fusion).

The sidecar, ``<model>.onnx.json``, says what the graph needs to be read: the classes, the
streams with their rates and window lengths, the window settings and the checkpoint's
calibrated operating points. ``simgesture.recognition.deploy.runtime`` runs the pair.
"""

from __future__ import annotations

import itertools
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from simgesture.atomic import atomic_path
from simgesture.jsonio import write_json
from simgesture.recognition.deploy.sidecar import (
    GRAPH_META_KEY,
    OPSET,
    PRESENT_INPUT,
    graph_digest,
    graph_meaning,
    sidecar_document,
    sidecar_path,
)
from simgesture.recognition.model.checkpoint import Recognizer

OUTPUT_ORDER = ("scores", "null", "llr", "attention")


class _Graph(nn.Module):
    """The recogniser as the graph computes it: standardise each present stream, run the
    model, return its outputs as a flat tuple in ``outputs`` order."""

    def __init__(self, recognizer: Recognizer) -> None:
        super().__init__()
        self.model = recognizer.model
        self.streams = len(recognizer.stream_ids)
        standardiser = recognizer.standardiser
        for i, stream_id in enumerate(recognizer.stream_ids):
            self.register_buffer(f"mean_{i}", torch.from_numpy(standardiser.mean[stream_id]))
            self.register_buffer(f"std_{i}", torch.from_numpy(standardiser.std[stream_id]))
        probe = self._run(*self.example(recognizer, batch=2))
        self.outputs = tuple(name for name in OUTPUT_ORDER if probe.get(name) is not None)

    @staticmethod
    def example(recognizer: Recognizer, batch: int) -> tuple[torch.Tensor, ...]:
        generator = torch.Generator().manual_seed(0)
        windows = [
            torch.randn(batch, s.length, s.channels, generator=generator) for s in recognizer.shapes
        ]
        return (*windows, torch.ones(batch, len(windows)))

    def _run(self, *inputs: torch.Tensor) -> dict[str, torch.Tensor | None]:
        *windows, present = inputs
        normalised = [
            (x - getattr(self, f"mean_{i}")) / getattr(self, f"std_{i}") * present[:, i, None, None]
            for i, x in enumerate(windows)
        ]
        # One stream per GRU call: onnxruntime steps a GRU node cheaply, so the packed calls'
        # block-diagonal zeros would only cost it (2.2 ms a window against 2.0 ms) and size.
        out = self.model(normalised, present, sequential=True)
        return {"scores": out.scores, "null": out.null, "llr": out.llr, "attention": out.attention}

    def forward(self, *inputs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        out = self._run(*inputs)
        return tuple(out[name] for name in self.outputs)


def export_onnx(recognizer: Recognizer, path: str | Path, source: str = "") -> Path:
    """Write ``recognizer`` to ``path`` as one ONNX graph (batch size free) and its sidecar
    beside it; ``source`` names the checkpoint in the sidecar. Returns the sidecar's path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    recognizer.model.eval()
    graph = _Graph(recognizer).eval()
    inputs = [*recognizer.stream_ids, PRESENT_INPUT]
    batch = {0: "batch"}
    with warnings.catch_warnings(), torch.no_grad(), atomic_path(path) as written:
        # The tracer warns that Python loops and shape reads are baked into the graph: they
        # are, on purpose (window lengths and stream counts are fixed per recogniser).
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        # torch marks this (TorchScript) exporter deprecated. Its torch.export successor
        # (dynamo=True, with onnxscript) writes the same graph, 6 GRU nodes and the same
        # latency and parity, but takes 36 s here against 3 s: too long for a mission's first
        # use of a checkpoint (recognition.deploy.inference) and for the tests' exports.
        warnings.simplefilter("ignore", DeprecationWarning)
        # Its notes on the GRU node's batch size and on slices it cannot fold: the graph is
        # exported at batch 2 and runs at any batch (tests/recognition/test_export.py).
        warnings.filterwarnings("ignore", category=UserWarning, module=r"torch\.onnx")
        torch.onnx.export(
            graph,
            _Graph.example(recognizer, batch=2),
            str(written),
            dynamo=False,
            input_names=inputs,
            output_names=list(graph.outputs),
            dynamic_axes={name: batch for name in (*inputs, *graph.outputs)},
            opset_version=OPSET,
        )
        document = sidecar_document(recognizer, graph.outputs, path.name, source)
        _stamp(written, graph_meaning(document))
    sidecar = sidecar_path(path)
    write_json(sidecar, {**document, "graph_sha256": graph_digest(path)})
    return sidecar


def _stamp(path: Path, meaning: dict[str, Any]) -> None:
    """Write ``meaning`` into the ONNX graph at ``path`` as metadata."""
    import onnx

    model = onnx.load(str(path))
    entry = model.metadata_props.add()
    entry.key, entry.value = GRAPH_META_KEY, json.dumps(meaning, sort_keys=True)
    onnx.save(model, str(path))


def every_mask(streams: int) -> np.ndarray:
    """(2**streams - 1, streams): each non-empty subset of present streams, a row each."""
    rows = [m for m in itertools.product((0.0, 1.0), repeat=streams) if any(m)]
    return np.array(rows, np.float32)


def parity(recognizer: Recognizer, path: str | Path, seed: int = 0) -> dict[str, float]:
    """Largest absolute difference, per output, between the exported graph at ``path`` and
    the checkpoint's model, over one window per non-empty mask of present streams. The windows
    are on the sensors' own scale (standard normal, times 3, plus 2), so the graph's
    normalisation is exercised."""
    from simgesture.recognition.deploy.runtime import OnnxRecognizer

    deployed = OnnxRecognizer.load(path)
    masks = every_mask(len(recognizer.stream_ids))
    rng = np.random.default_rng(seed)
    windows = {
        s.stream_id: (rng.normal(size=(len(masks), s.length, s.channels)) * 3 + 2).astype(
            np.float32
        )
        for s in recognizer.shapes
    }
    feeds = deployed.feeds(windows)
    feeds[deployed.present_input] = masks
    got = deployed.run(feeds)
    tensors, _ = recognizer.tensors(windows)
    present = torch.from_numpy(masks)
    tensors = [t * present[:, i, None, None] for i, t in enumerate(tensors)]
    recognizer.model.eval()
    with torch.inference_mode():
        want = recognizer.model(tensors, present)
    return {
        name: float(np.abs(got[name] - getattr(want, name).numpy()).max())
        for name in deployed.outputs
    }
