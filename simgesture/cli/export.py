"""``simgesture export CHECKPOINT --out MODEL.onnx``: a checkpoint as one ONNX graph and its
JSON sidecar (``simgesture.recognition.deploy.export``), then its parity with the checkpoint."""

from __future__ import annotations

import argparse
from pathlib import Path

from simgesture.atomic import check_writable


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture export``."""
    parser = commands.add_parser(
        "export",
        help="write a checkpoint as one ONNX graph and a JSON sidecar",
        description="Write a checkpoint as one ONNX graph and a JSON sidecar (see "
        "simgesture.recognition.deploy.export), then check its parity with the checkpoint on "
        "every mask of present streams.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("checkpoint", help="a recogniser checkpoint (.pt)")
    parser.add_argument("--out", required=True, help="the ONNX file to write (e.g. model.onnx)")
    parser.set_defaults(handler=_export)


def _export(args: argparse.Namespace) -> int:
    from simgesture.recognition.deploy import export
    from simgesture.recognition.model.checkpoint import Recognizer

    out = Path(args.out)
    if out.suffix != ".onnx":
        raise ValueError(f"--out: {out} should end in .onnx (missions pick the runtime by it)")
    check_writable(out, "--out")
    check_writable(export.sidecar_path(out), "--out's sidecar")
    recognizer = Recognizer.load(args.checkpoint)
    sidecar = export.export_onnx(recognizer, out, source=Path(args.checkpoint).name)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB) and {sidecar}")
    differences = export.parity(recognizer, out)
    print(
        f"parity with the checkpoint, {2 ** len(recognizer.stream_ids) - 1} masks of present "
        "streams, largest absolute difference: "
        + ", ".join(f"{name} {value:.1e}" for name, value in differences.items())
    )
    return 0
