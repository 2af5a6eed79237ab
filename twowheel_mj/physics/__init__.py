"""The MuJoCo vehicle and how it is stepped: the physics that the closed form is compared with.

Holds the vehicle (its parameters, the servo numbers derived from them, the MjSpec it compiles
to and the lookup of its names), the stepping core (settle, command, step, record, check),
`sim` (a program driven open loop or through a controller), `trajectory` (the measured run and
its CSV / npz forms) and `analysis` (a run measured against the closed form: circle fit, rates,
pose errors).

May import: `twowheel_mj.utils`, `twowheel_mj.analytic`, mujoco and numpy.
"""
