"""``cocarry bench NAME``: dispatch to one benchmark module (``cocarry.bench.NAME``)."""

from __future__ import annotations

import importlib
import sys

BENCHMARKS = {
    "wpg": "cocarry.bench.wpg",
    "wbc": "cocarry.bench.wbc",
    "sim": "cocarry.bench.sim",
    "campaign": "cocarry.bench.campaign",
    "loop": "cocarry.bench.loop",
}


def main(argv: list[str]) -> int:
    """Run ``cocarry bench NAME [ARGS...]``."""
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: cocarry bench {{{','.join(BENCHMARKS)}}} [--json] [ARGS...]")
        return 0
    name = argv[0]
    if name not in BENCHMARKS:
        print(
            f"cocarry bench: unknown benchmark {name!r}; valid benchmarks: {', '.join(BENCHMARKS)}",
            file=sys.stderr,
        )
        return 2
    return int(importlib.import_module(BENCHMARKS[name]).main(argv[1:]) or 0)
