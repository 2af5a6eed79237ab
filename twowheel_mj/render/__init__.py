"""Pictures of the physics: offscreen frames and videos of a run, and the colours they share.

Holds `gl` (which OpenGL backend MuJoCo renders with, chosen before its first import), `palette`
(segment colours, the same in videos and figures) and the video renderer.

May import: `twowheel_mj.utils`, `twowheel_mj.analytic`, `twowheel_mj.physics`.
"""
