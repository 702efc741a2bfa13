"""tcal: calibrate and point the tracking turntable of a vehicle-borne EO system.

The Python face of the tcal library (SPEC 5.5), built by the project's CMake
build into build/<preset>/python (put that folder on PYTHONPATH) or installed
with it. Degrees everywhere; arrays broadcast as in numpy.

    import tcal
    cal = tcal.load_calibration("fine.json")
    az, el = cal.display(heading, pitch, roll, enc_az, enc_el)
    r = tcal.fine("sightings.csv", terms="auto")
    r.calibration, r.covariance, r.residuals

Errors raise tcal.InputError (bad input, naming file, line and column) or
tcal.ModelError, both tcal.Error (a RuntimeError), with the messages of the
command line.
"""
from ._tcal import (  # noqa: F401
    Calibration,
    Error,
    FineResult,
    InputError,
    ModelError,
    Monitor,
    __version__,
    check,
    compare,
    fine,
    load_calibration,
    parse_calibration,
    simulate,
    target,
    verify,
)

__all__ = [
    "Calibration", "Error", "FineResult", "InputError", "ModelError", "fine",
    "load_calibration", "parse_calibration", "simulate", "target", "verify",
]
