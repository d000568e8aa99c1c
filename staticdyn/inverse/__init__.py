"""Dynamic optimization on prescribed kinematics: :func:`dynamic_inverse` (De Groote et al.
2016's muscle redundancy solver, OpenSim Moco's ``MocoInverse``)."""
