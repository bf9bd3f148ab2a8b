"""Closed-loop carrying runs: scenario -> simulation -> log, plots, summary (``cocarry run``)."""
