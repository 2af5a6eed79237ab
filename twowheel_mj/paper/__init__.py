"""What a reader of the paper sees: its experiments run in physics, as figures and a report.

Holds the paper's experiments and their runs, `plots` (the figures redrawn from simulation),
the report's text, and the paper's own Section IV descriptions beside what ours measured.

May import: every layer below it (`utils`, `analytic`, `physics`, `render`, `control`, `study`);
only the commands import it.
"""
