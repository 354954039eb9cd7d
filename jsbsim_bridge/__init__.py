"""jsbsim_bridge: couples the inflow FMU to JSBSim's AH-1S.  Imports go one way: inflow_core <- rotor_inflow_fmu <-
jsbsim_bridge."""
