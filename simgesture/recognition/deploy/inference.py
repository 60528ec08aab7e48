"""Which engine runs a checkpoint at a mission's batch of one: onnxruntime by default, torch by
choice.

onnxruntime runs the exported graph of the same weights about three times faster than torch at
batch 1, with the same decisions (``tests/missions/test_inference.py``). The graph is made
from the checkpoint on first use (``simgesture export``'s code, parity checked) and kept in a
cache keyed by the checkpoint's bytes and the code that computes and exports it, so a changed
checkpoint or model code gets its own graph, and a damaged cached graph is made again. The
cache lives in ``$SIMGESTURE_CACHE``, else ``$XDG_CACHE_HOME/simgesture``, else
``~/.cache/simgesture``.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from simgesture.recognition.deploy.engines import DEFAULT_ENGINE, ENGINES, TORCH
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer

# The graph must compute what the checkpoint computes: export prints 5.7e-6 for the bundled one.
PARITY_TOLERANCE = 1e-4


def cache_root() -> Path:
    """Where made graphs are kept (see the module docstring)."""
    if os.environ.get("SIMGESTURE_CACHE"):
        return Path(os.environ["SIMGESTURE_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "simgesture"


def _cache_key(checkpoint: Path) -> str:
    import torch

    from simgesture.recognition import model
    from simgesture.recognition.deploy import export

    digest = hashlib.sha256(checkpoint.read_bytes())
    # The graph depends on the code that computes and exports it too: the model's modules,
    # the exporter, torch's version. Any change there makes (and checks) a new graph.
    sources = [*sorted(Path(model.__file__).parent.glob("*.py")), Path(export.__file__)]
    for source in sources:
        digest.update(source.read_bytes())
    digest.update(torch.__version__.encode())
    return digest.hexdigest()[:32]


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """One process at a time makes a graph (a study's workers start together)."""
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / ".lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _export_checked(recognizer: Recognizer, graph: Path, checkpoint: Path) -> None:
    from simgesture.recognition.deploy.export import export_onnx, parity

    export_onnx(recognizer, graph, source=str(checkpoint))
    worst = parity(recognizer, graph)
    if max(worst.values()) > PARITY_TOLERANCE:
        shutil.rmtree(graph.parent, ignore_errors=True)
        raise CheckpointError(
            f"{checkpoint}: its ONNX graph differs from the checkpoint by up to "
            f"{max(worst.values()):.2g} ({worst}); run it with --inference torch"
        )


def cached_graph(checkpoint: Path, recognizer: Recognizer | None = None):
    """The ``OnnxRecognizer`` of ``checkpoint``'s graph, made and cached on first use."""
    from simgesture.recognition.deploy.runtime import OnnxRecognizer

    folder = cache_root() / "onnx" / _cache_key(checkpoint)
    graph = folder / "model.onnx"
    with _locked(folder):
        if graph.is_file():
            try:
                return OnnxRecognizer.load(graph)
            except CheckpointError:  # damaged (a full disk, an interrupted copy): make it again
                graph.unlink()
        _export_checked(recognizer or Recognizer.load(checkpoint), graph, checkpoint)
        return OnnxRecognizer.load(graph)


def load_for_inference(path: Path, engine: str = DEFAULT_ENGINE):
    """The recogniser in ``path`` (a checkpoint, or a graph ``simgesture export`` wrote) ready
    to classify with ``engine``."""
    if engine not in ENGINES:
        raise ValueError(f"unknown inference engine {engine!r}: expected one of {ENGINES}")
    if path.suffix == ".onnx":
        if engine == TORCH:
            raise CheckpointError(f"{path}: an exported graph runs through onnxruntime only")
        from simgesture.recognition.deploy.runtime import OnnxRecognizer

        return OnnxRecognizer.load(path)
    recognizer = Recognizer.load(path)
    if engine == TORCH:
        return recognizer
    return cached_graph(path, recognizer)
