"""The benchmark suite: ``python -m bench`` runs every figure and writes bench/RESULTS.md.

Modules, one per figure: :mod:`bench.parser` (a), :mod:`bench.cpu` (b), :mod:`bench.wire` (c, e),
:mod:`bench.fleet` (d), :mod:`bench.memory` (f); :mod:`bench.bare` is the bare ``asyncio.Protocol``
client every client figure is compared with, :mod:`bench.loops` the event loops (default, uvloop, a
counting one). Peers in helper processes: :mod:`bench.emulators` serves many emulated robots from one
process, :mod:`bench.responder` many cheap paced stand-ins (the fleet rows). Timing is measured and
reported, never asserted.
"""
