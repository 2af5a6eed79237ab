"""The input checks under their former module name; `twowheel_mj.inputs` is the one to import."""

from twowheel_mj.inputs import (  # noqa: F401
    MAX_MAGNITUDE,
    choice,
    finite_array,
    finite_number,
    integer,
    positive,
    positive_array,
    require,
)
