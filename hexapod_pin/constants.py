"""Physical constants, defined once (SI units)."""

#: Standard gravity [m/s^2] (the CGPM's conventional value): the models' default gravity and the unit ``g`` of the
#: accelerometers' noise densities.
STANDARD_GRAVITY = 9.80665
