"""The closed form: the paper's kinematics, motion types, segment programs and motion profiles.

Holds `kinematics` (eqs 5-7, the turning radius, Lemma 1, the constant-speed arcs), `motion`
(the nine motion types of Table 1), `segments` (constant-speed segments, programs and their
planned poses), `programs` (the stadium and the bow-tie, and programs as JSON) and `profiles`
(the ramped wheel-speed commands a program is driven with, with their exact poses).

May import: numpy and `twowheel_mj.utils`. No MuJoCo here: everything is exact arithmetic.
"""
