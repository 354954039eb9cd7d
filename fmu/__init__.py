"""rotor_inflow_fmu: the FMI 2.0/3.0 co-simulation export of the inflow core (installed under this name because
`fmu` is taken on PyPI).  Imports go one way: inflow_core <- rotor_inflow_fmu <- jsbsim_bridge."""
