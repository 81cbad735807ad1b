"""The regression gate: compare a metrics table with a committed baseline
(:mod:`.regress`, ``python -m benchmarks.regress``) and re-make a baseline
(:mod:`.baseline`, ``python -m benchmarks.baseline``); docs/gate.md.
"""
