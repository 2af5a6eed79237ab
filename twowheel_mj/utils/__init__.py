"""The layer under all the others: input checks, output files, progress lines, shipped data.

Holds `inputs` (checks of numbers, choices and input files at the public boundary, each error a
one-line `ValueError` naming the input), `outputs` (files checked before any work and written
whole or not at all), `progress` (a progress line on stderr, silent off a terminal) and
`resources` (where the shipped MJCF models and example programs live).

May import: the standard library and numpy only; nothing else of twowheel_mj.
"""
