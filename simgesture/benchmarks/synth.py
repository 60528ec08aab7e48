"""``simgesture bench synth``: seconds to synthesise (and write) one protocol session.

Target: an 8-minute session in at most 5 s on one core. The figure is also given per 8 minutes
of recording, since a drawn session's length varies with the participant's tempo.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from simgesture.streams.devices import DECIMALS, standard_manifest
from simgesture.streams.synth import plan_dataset, synthesize_session


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    from simgesture.streams.writer import write_raw_session

    manifest = standard_manifest()
    print(
        f"{'session':8s} {'length':>8s} {'script':>7s} {'sampling':>9s} "
        f"{'synth':>7s} {'write':>7s} {'synth per 8 min':>16s}"
    )
    with tempfile.TemporaryDirectory() as folder:
        for style, conditions in plan_dataset(args.sessions, 1, args.seed, manifest):
            started = time.perf_counter()
            raw, split = synthesize_session(style, conditions)
            synthesised = time.perf_counter()
            write_raw_session(folder, manifest, raw, decimals=DECIMALS)
            written = time.perf_counter()
            length = raw.labels[-1].end
            synth_s = synthesised - started
            print(
                f"{raw.key:8s} {length / 60:6.1f} m {split.script:6.2f}s "
                f"{split.sampling:8.2f}s {synth_s:6.2f}s {written - synthesised:6.2f}s "
                f"{synth_s * 480.0 / length:14.2f} s"
            )
