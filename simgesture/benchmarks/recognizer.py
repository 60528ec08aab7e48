"""``simgesture bench recognizer``: size, FLOPs, latency and training time of the recogniser.

For each named config (compact and paper), built in the same run on the standard input set —
eight modality streams for a 3.0 s window: acc (3 ch), gyro (3 ch) and quat (4 ch) of both
watches at 100 Hz (300 samples) and capa (4 ch) of both gloves at 50 Hz (150 samples); 20
classes — it reports:

* parameters (``GestureRecognizer.parameter_count``);
* FLOPs per window (batch 1, eval mode) counted by ``torch.utils.flop_counter.FlopCounterMode``
  (a multiply-add counts 2; convolutions and matrix products only, elementwise work is not
  counted), for the batched encoders and for ``sequential=True``;
* batch-1 latency per window on one thread, in inference mode, for the batched encoders and
  for ``sequential=True`` (the same weights evaluated one modality after another), and their
  ratio, the batched encoders' speed-up; and, unless ``--no-onnx``, the same weights exported
  with ``simgesture export`` and run by onnxruntime on one thread (normalisation inside the
  graph, as deployed). Each mode is warmed up first. A figure is the best of several repeats
  of the median over batches of calls (noise only ever slows a run down);
* training time: Adam (lr 1e-4) steps on batches of 32 random windows, cross-entropy on the
  fused scores, in train mode, on a stated number of threads; given per step, per 1,000
  training windows and per epoch of ``--epoch-windows`` windows (optimisation only: no data
  loading, modality dropout or validation pass). A config whose first step is slow (the paper
  config) is timed on a couple of single steps only.

Then one line per config against the compact config's targets (≤ 0.5 M parameters,
≤ 0.1 GFLOP and ≤ 3 ms per window, batched and in onnxruntime, whose moonshot is ≤ 1 ms), and
the compact/paper ratios.

Last (unless ``--no-schedules``), the training schedules on real training
(``simgesture.benchmarks.schedules``): seconds per 1,000 training windows, epochs to converge
and time to the same validation F1, for the default ``fast`` schedule and the ``paper`` one in
the same run.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.flop_counter import FlopCounterMode

from simgesture.recognition.deploy.threads import torch_threads
from simgesture.recognition.model.config import BASELINE, NAMED_CONFIGS, named_config
from simgesture.recognition.model.encoders import StreamShape
from simgesture.recognition.model.network import GestureRecognizer

CLASSES = 20
BATCH = 32  # training batch size, as TrainSettings
LEARNING_RATE = 1e-4  # as TrainSettings
TARGET_PARAMETERS = 0.5e6
TARGET_GFLOP = 0.1
TARGET_LATENCY_MS = 3.0
MOONSHOT_LATENCY_MS = 1.0


def standard_streams() -> list[StreamShape]:
    """The eight streams of a 3.0 s window, in the standard manifest's order."""
    streams = []
    for side in ("left", "right"):
        streams += [
            StreamShape(f"watch_{side}.acc", 3, 300),
            StreamShape(f"watch_{side}.gyro", 3, 300),
            StreamShape(f"watch_{side}.quat", 4, 300),
            StreamShape(f"glove_{side}.capa", 4, 150),
        ]
    return streams


def random_inputs(
    streams: list[StreamShape], batch: int, generator: torch.Generator
) -> list[torch.Tensor]:
    return [torch.randn(batch, s.length, s.channels, generator=generator) for s in streams]


def flops_per_window(
    model: GestureRecognizer, inputs: list[torch.Tensor], sequential: bool
) -> float:
    """FLOPs of one eval-mode forward pass over ``inputs`` (batch 1)."""
    model.eval()
    with torch.inference_mode(), FlopCounterMode(display=False) as counter:
        model(inputs, sequential=sequential)
    return float(counter.get_total_flops())


def best_per_call(
    runners: dict[str, Callable[[], object]],
    repeats: int,
    warmup: int,
    batches: int,
    batch_seconds: float,
) -> dict[str, float]:
    """Seconds per call of each runner, on one thread, in inference mode.

    Each runner is warmed up with ``warmup`` calls, whose last half sizes a batch of calls to
    about ``batch_seconds``. Per repeat, the median per-call time over ``batches`` batches; the
    best repeat counts. The runners alternate within a repeat, so drift hits all alike."""
    calls: dict[str, int] = {}
    best = dict.fromkeys(runners, math.inf)
    with torch_threads(1), torch.inference_mode():
        for name, run in runners.items():
            times = []
            for _ in range(warmup):
                start = time.perf_counter()
                run()
                times.append(time.perf_counter() - start)
            estimate = statistics.median(times[len(times) // 2 :])
            calls[name] = max(1, round(batch_seconds / estimate))
        for _ in range(repeats):
            for name, run in runners.items():
                per_call = []
                for _ in range(batches):
                    start = time.perf_counter()
                    for _ in range(calls[name]):
                        run()
                    per_call.append((time.perf_counter() - start) / calls[name])
                best[name] = min(best[name], statistics.median(per_call))
    return best


def onnx_runner(
    model: GestureRecognizer, inputs: list[torch.Tensor], folder: Path
) -> Callable[[], object]:
    """A batch-1 call of ``model`` exported to ONNX and run by onnxruntime on one thread
    (normalisation inside the graph, as deployed)."""
    from simgesture.recognition.data.normalisation import Standardiser
    from simgesture.recognition.data.windows import WindowSettings
    from simgesture.recognition.deploy.export import export_onnx
    from simgesture.recognition.deploy.runtime import OnnxRecognizer
    from simgesture.recognition.model.checkpoint import Recognizer

    ids = [s.stream_id for s in model.streams]
    identity = Standardiser(
        {s.stream_id: np.zeros(s.channels, np.float32) for s in model.streams},
        {s.stream_id: np.ones(s.channels, np.float32) for s in model.streams},
    )
    window = WindowSettings()
    recognizer = Recognizer(
        model,
        ids,
        [s.length / window.length_s for s in model.streams],
        [f"c{i}" for i in range(model.classes)],
        identity,
        window,
    )
    export_onnx(recognizer, folder / "model.onnx")
    deployed = OnnxRecognizer.load(folder / "model.onnx", threads=1)
    feeds = deployed.feeds({i: x.numpy() for i, x in zip(ids, inputs, strict=True)})
    return lambda: deployed.run(feeds)


def train_step_seconds(
    model: GestureRecognizer,
    streams: list[StreamShape],
    threads: int,
    warmup: int,
    steps: int,
    repeats: int,
    slow_step_s: float,
    generator: torch.Generator,
) -> tuple[float, int]:
    """Seconds per optimisation step on a batch of ``BATCH`` random windows, and the number of
    steps timed. After ``warmup`` steps, the best of ``repeats`` means over ``steps`` steps; a
    model whose first step takes over ``slow_step_s`` gets no further warm-up and at most two
    repeats of one step."""
    model.train()
    optimiser = torch.optim.Adam(model.parameters(), lr=LEARNING_RATE)
    inputs = random_inputs(streams, BATCH, generator)
    labels = torch.randint(CLASSES, (BATCH,), generator=generator)

    def step() -> None:
        loss = F.cross_entropy(model(inputs).scores, labels)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()

    with torch_threads(threads):
        start = time.perf_counter()
        step()
        if time.perf_counter() - start > slow_step_s:
            steps, repeats = 1, min(repeats, 2)
        else:
            for _ in range(warmup - 1):
                step()
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(steps):
                step()
            best = min(best, (time.perf_counter() - start) / steps)
    return best, steps * repeats


def bench_config(
    name: str, fusion: str, args: argparse.Namespace, train_threads: int
) -> dict[str, float | str]:
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(0)
    streams = standard_streams()
    model = GestureRecognizer(streams, CLASSES, named_config(name, fusion=fusion))
    window = random_inputs(streams, 1, generator)
    model.eval()
    runners = {
        "batched": lambda: model(window),
        "sequential": lambda: model(window, sequential=True),
    }
    with tempfile.TemporaryDirectory() as folder:
        onnx = None if args.no_onnx else onnx_runner(model, window, Path(folder))
        if onnx is not None:
            runners["onnxruntime"] = onnx
        latency = best_per_call(
            runners, args.repeats, args.warmup, args.batches, args.batch_seconds
        )
    step_s, timed_steps = train_step_seconds(
        model,
        streams,
        train_threads,
        args.train_warmup,
        args.train_steps,
        args.repeats,
        args.slow_step,
        generator,
    )
    return {
        "config": name,
        "parameters": float(model.parameter_count()),
        "gflop": flops_per_window(model, window, sequential=False) / 1e9,
        "gflop_sequential": flops_per_window(model, window, sequential=True) / 1e9,
        "latency_ms": latency["batched"] * 1e3,
        "latency_sequential_ms": latency["sequential"] * 1e3,
        "latency_onnx_ms": latency.get("onnxruntime", math.nan) * 1e3,
        "speedup": latency["sequential"] / latency["batched"],
        "train_step_s": step_s,
        "train_steps_timed": float(timed_steps),
        "train_s_per_1k": step_s / BATCH * 1000,
        "train_s_per_epoch": step_s / BATCH * args.epoch_windows,
    }


def _onnxruntime_version() -> str:
    import onnxruntime

    return onnxruntime.__version__


def _target_line(r: dict[str, float | str]) -> str:
    def check(label: str, value: float, limit: float, text: Callable[[float], str]) -> str:
        verdict = "met" if value <= limit else "NOT met"
        return f"{label} {text(value)} <= {text(limit)} {verdict}"

    checks = [
        check(
            "parameters", float(r["parameters"]), TARGET_PARAMETERS, lambda v: f"{v / 1e6:.3g} M"
        ),
        check("FLOPs", float(r["gflop"]), TARGET_GFLOP, lambda v: f"{v:.3g} GFLOP"),
        check(
            "batched latency", float(r["latency_ms"]), TARGET_LATENCY_MS, lambda v: f"{v:.3g} ms"
        ),
    ]
    if math.isfinite(float(r["latency_onnx_ms"])):
        onnx = float(r["latency_onnx_ms"])
        moonshot = "met" if onnx <= MOONSHOT_LATENCY_MS else "not met"
        checks.append(
            check("onnxruntime latency", onnx, TARGET_LATENCY_MS, lambda v: f"{v:.3g} ms")
            + f" (moonshot <= {MOONSHOT_LATENCY_MS:g} ms {moonshot})"
        )
    return f"{r['config']:8s} vs compact targets: " + "; ".join(checks)


def _ratio(compact: dict, paper: dict, key: str) -> str:
    ratio = compact[key] / paper[key]
    return f"{ratio:.4f} (paper {1 / ratio:.1f}x)"


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    configs = [c.strip() for c in args.configs.split(",") if c.strip()]
    unknown = sorted(set(configs) - set(NAMED_CONFIGS))
    if unknown or not configs:
        hint = (
            " (the baseline has no encoders, FLOPs or epochs to benchmark)"
            if BASELINE in unknown
            else ""
        )
        raise ValueError(
            f"--configs: unknown {unknown}; expected some of {sorted(NAMED_CONFIGS)}" + hint
        )
    if (
        args.repeats < 1
        or args.epoch_windows < 1
        or args.batches < 1
        or args.train_steps < 1
        or args.train_warmup < 1
        or args.batch_seconds <= 0
        or args.train_threads < 0
    ):
        raise ValueError("counts must be positive (--train-threads: 0 or more)")
    if args.warmup < 20:
        raise ValueError("--warmup: at least 20 calls")
    default_threads = torch.get_num_threads()
    train_threads = args.train_threads or default_threads
    thread_source = "set by --train-threads" if args.train_threads else "torch default"

    started = time.perf_counter()
    streams = standard_streams()
    watch = [s for s in streams if s.stream_id.startswith("watch")]
    glove = [s for s in streams if s.stream_id.startswith("glove")]
    print(
        f"recognizer, {args.fusion} fusion, {CLASSES} classes, {len(streams)} streams per "
        f"3.0 s window: {len(watch)} watch x {watch[0].length} samples, {len(glove)} glove x "
        f"{glove[0].length}; torch {torch.__version__}"
    )
    print(
        f"latency: batch 1, 1 thread, inference mode (torch batched and sequential; the same "
        f"weights in onnxruntime {_onnxruntime_version()}), {args.warmup} warm-up calls per "
        f"mode, best of {args.repeats} repeats of the median of {args.batches} batches of calls"
    )
    print(
        f"training: Adam lr {LEARNING_RATE:g}, batch {BATCH}, random inputs, {train_threads} "
        f"thread(s) ({thread_source}); epoch = {args.epoch_windows} windows, "
        "optimisation only"
    )
    header = (
        f"{'config':8s} {'params':>9s} {'GFLOP/win':>9s} {'(seq)':>7s} "
        f"{'batched ms':>10s} {'seq ms':>8s} {'onnx ms':>8s} {'speed-up':>8s} {'s/step':>7s} "
        f"{'(steps)':>7s} {'s/1k win':>8s} {'s/epoch':>8s}"
    )
    print(header)
    results = []
    for name in configs:
        r = bench_config(name, args.fusion, args, train_threads)
        results.append(r)
        print(
            f"{r['config']:8s} {r['parameters'] / 1e6:7.3f} M {r['gflop']:9.4f} "
            f"{r['gflop_sequential']:7.4f} {r['latency_ms']:10.2f} "
            f"{r['latency_sequential_ms']:8.2f} {r['latency_onnx_ms']:8.2f} "
            f"{r['speedup']:7.2f}x "
            f"{r['train_step_s']:7.3f} {int(r['train_steps_timed']):7d} "
            f"{r['train_s_per_1k']:8.2f} {r['train_s_per_epoch']:8.2f}",
            flush=True,
        )
    for r in results:
        print(_target_line(r))
    by_name = {r["config"]: r for r in results}
    if "compact" in by_name and "paper" in by_name:
        compact, paper = by_name["compact"], by_name["paper"]
        print(
            f"compact/paper: parameters {_ratio(compact, paper, 'parameters')}, "
            f"FLOPs {_ratio(compact, paper, 'gflop')}, "
            f"latency {_ratio(compact, paper, 'latency_ms')} batched, "
            f"{_ratio(compact, paper, 'latency_sequential_ms')} sequential"
        )
    if not args.no_schedules:
        from simgesture.benchmarks.schedules import compare_schedules, print_comparison

        print(
            "schedules: compact config trained on LOPO fold P01 of synth 3 participants x 2 "
            f"sessions (seed 1), {torch.get_num_threads()} thread(s)",
            flush=True,
        )
        print_comparison(compare_schedules(max_epochs={"paper": args.paper_epochs}))
    print(f"took {time.perf_counter() - started:.0f} s")
