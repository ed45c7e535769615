"""A run's figures, computed as it goes, and its verdict.

`streaming` holds the accumulators (running extrema, window moments, band exits, crossings);
`closed_loop` and `constant_speed` the figures of each kind of run built from them; `verdict`
what a run's figures say about it (settled, oscillating, diverged, the prescribed motion held).
"""
