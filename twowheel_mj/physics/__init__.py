"""The MuJoCo vehicle and how it is stepped: the physics that the closed form is compared with.

Holds the vehicle: `params` (`VehicleParams`: fields, presets, readers), `servo` (the servo
numbers derived from them), `ros` (the ROS 2 parameter mapping), `chassis` (the chassis plate),
`spec` (the MjSpec it compiles to), `names` (its MJCF names, resolved once by `VehicleIndex`) and
`vehicle` (the compiled `Vehicle` and its `Geometry`). The stepping core: `faults` (the fault
checks and `SimulationError`), `feedforward` (the servos' load model), `engines` (one simulation
or a batch: settle, command, step), `sources` (open-loop schedules and controllers), `loop`
(record and check) and `assembly` (a recording as a `Trajectory`). Then `sim` (a program driven
open loop or through a controller), `trajectory` (the measured run and its CSV / npz forms) and
`analysis` (a run measured against the closed form: circle fit, rates, pose errors).

May import: `twowheel_mj.utils`, `twowheel_mj.analytic`, mujoco and numpy.
"""
