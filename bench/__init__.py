"""The benchmark suite: ``python -m bench`` runs every figure and writes bench/RESULTS.md.

Modules, one per figure: :mod:`bench.parser` (a), :mod:`bench.cpu` (b), :mod:`bench.wire` (c, e),
:mod:`bench.fleet` (d), :mod:`bench.memory` (f); :mod:`bench.emulators` serves many emulated robots
from one helper process. Timing is measured and reported, never asserted.
"""
