"""Benchmarks (docs/DESIGN.md §7). Each module exposes ``run(runs=None, cases=None, log=print)``
yielding one dict per case with the keys of docs/DESIGN.md §7 (extra keys allowed)."""
