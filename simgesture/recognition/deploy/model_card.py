"""``simgesture info MODEL``: what a checkpoint or exported graph is and where it came from.

Printed: the kind of recogniser, its streams, classes and window; how it was trained (split,
fold, best epoch, validation F1); its provenance (training, validation and test participants,
the data and the command and seed that made them, the training command, the commit); and the
operating points it carries with what they achieved on the validation sessions.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from simgesture.provenance import describe_code
from simgesture.recognition.model.device_subsets import INFO_KEY as SUBSETS_KEY
from simgesture.recognition.model.device_subsets import MIN_SUBSET_ACCURACY


def _document(path: Path) -> dict[str, Any]:
    """The model's metadata, from a checkpoint (.pt) or an ONNX graph's sidecar (.onnx)."""
    if path.suffix == ".onnx":
        from simgesture.recognition.deploy.runtime import _read_sidecar

        document = _read_sidecar(path)
        document["source"] = f"ONNX graph, exported from {document.get('source_checkpoint')}"
        return document
    from simgesture.recognition.model.checkpoint import Recognizer

    recognizer = Recognizer.load(path)
    return {
        "source": "checkpoint",
        "kind": recognizer.kind,
        "config": recognizer.config.to_dict(),
        "classes": recognizer.classes,
        "null_class": recognizer.has_null,
        "streams": [
            {"id": s.stream_id, "channels": s.channels, "samples": s.length, "rate_hz": r}
            for s, r in zip(recognizer.shapes, recognizer.rates_hz, strict=True)
        ],
        "window": {
            "length_s": recognizer.window.length_s,
            "step_s": recognizer.window.step_s,
            "threshold": recognizer.window.threshold,
        },
        "info": recognizer.info,
    }


def people(ids: Sequence[str]) -> str:
    """Participant ids, runs of consecutive numbers shortened: ``P05-P44 (40)``."""
    if not ids:
        return "none"
    runs: list[list[str]] = []
    for item in sorted(ids):
        match = re.fullmatch(r"(\D*)(\d+)", item)
        last = runs[-1][-1] if runs else None
        previous = re.fullmatch(r"(\D*)(\d+)", last) if last else None
        if (
            match
            and previous
            and match[1] == previous[1]
            and len(match[2]) == len(previous[2])
            and int(match[2]) == int(previous[2]) + 1
        ):
            runs[-1].append(item)
        else:
            runs.append([item])
    text = ", ".join(run[0] if len(run) == 1 else f"{run[0]}-{run[-1]}" for run in runs)
    return f"{text} ({len(ids)})"


def _points(info: dict[str, Any]) -> list[str]:
    lines = []
    for key, rule in (("operating_points", "agreement"), ("operating_points_evidence", "evidence")):
        stored = info.get(key)
        if not stored:
            continue
        validation = stored.get("validation", {})
        missed = sorted(c for c, p in stored.get("classes", {}).items() if p.get("status") != "met")
        rate = validation.get("fa_per_min")
        lines.append(
            f"  {rule}: recall {validation.get('recall', float('nan')):.3f}"
            + (f", {rate:.2f} false activations per Null minute" if rate is not None else "")
            + f" on {validation.get('instances', '?')} validation gestures"
            + (f"; target missed by {', '.join(missed)}" if missed else "; every class met")
        )
    return lines or ["  none (missions use the Null calibration, or the scenario's min_margin)"]


def describe(path: str | Path) -> str:
    """The model card of the checkpoint or ONNX graph at ``path``."""
    path = Path(path)
    document = _document(path)
    info = document.get("info", {})
    config = document.get("config", {})
    classes = list(document.get("classes", []))
    what = (
        "linear baseline"
        if document.get("kind") == "baseline"
        else f"deep recogniser ({config.get('fusion', '?')} fusion, D = {config.get('width', '?')})"
    )
    window = document.get("window", {})
    lines = [
        f"{path}: {what}, {document['source']}",
        "streams: "
        + ", ".join(
            f"{s['id']} ({s['channels']} ch, {s['rate_hz']:g} Hz, {s['samples']} samples)"
            for s in document.get("streams", [])
        ),
        f"classes ({len(classes)}{' + Null' if document.get('null_class') else ''}): "
        + ", ".join(classes),
        f"window: {window.get('length_s')} s, step {window.get('step_s')} s, label coverage "
        f"{window.get('threshold')}",
        f"trained: config {info.get('config', '?')}, split {info.get('split', '?')}, fold "
        f"{info.get('fold', '?')}, best epoch {info.get('best_epoch', '?')}, validation macro "
        f"F1 {info.get('validation_f1', float('nan')):.3f}",
    ]
    if "modality_dropout" in config:
        lines.append(
            f"training masks: each stream hidden {config['modality_dropout']:g}, each device "
            f"{config.get('device_dropout', 0.0):g} of windows"
        )
    provenance = info.get("provenance")
    if not provenance:
        lines.append("provenance: not recorded (a checkpoint trained before they recorded it)")
    else:
        who = provenance.get("participants", {})
        data = dict(provenance.get("data", {}))
        lines += [
            f"participants: train {people(who.get('train', []))}; validation "
            f"{people(who.get('validation', []))}; test {people(who.get('test', []))}",
            f"data: {data.pop('path', '?')} ({data.pop('name', '?')})",
            *[f"  {key}: {value}" for key, value in data.items()],
            f"training command: {provenance.get('command') or 'not from the command line'}",
            f"training seed: {provenance.get('seed')}",
            f"code: {describe_code(provenance.get('code', {}))}, torch "
            f"{provenance.get('code', {}).get('torch', '?')}",
        ]
        if provenance.get("recorded"):
            lines.append(f"provenance recorded {provenance['recorded']}")
    lines += ["operating points (chosen on the validation participants):", *_points(info)]
    lines.append(_sensors(info))
    return "\n".join(lines)


def _size(subset: str) -> int:
    return subset.count("+")


def _sensors(info: dict) -> str:
    """Which subsets of its devices the checkpoint can decide from (``device_subsets``)."""
    subsets = info.get(SUBSETS_KEY)
    if not subsets:
        return "device subsets: not measured (`simgesture sensors`): any live device is used"
    weak = [
        f"{name} ({accuracy:.2f})"
        for name, accuracy in sorted(subsets["accuracy"].items(), key=lambda kv: kv[1])
        if accuracy < MIN_SUBSET_ACCURACY
    ]
    return (
        f"device subsets (gesture-window accuracy, {subsets['measured_on']}): too weak to "
        f"decide from, below {MIN_SUBSET_ACCURACY:g}: {', '.join(weak) or 'none'}; "
        f"all devices {subsets['accuracy'][max(subsets['accuracy'], key=_size)]:.3f}"
    )
