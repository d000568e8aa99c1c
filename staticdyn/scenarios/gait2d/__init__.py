"""The predictive 2-D gait scenario (seed ``predictive_2d_gait.txt``; docs/scenarios/gait2d.md):
one symmetric walking step of a planar skeleton with the muscle forces as design variables
tied to the joint torques by constant moment arms, the ground reaction from the zero-moment
point (or the toolkit's contact spheres), solved by direct collocation.

Modules, one job each: :mod:`.spec` (the seed's task and every choice), :mod:`.model` (the
skeleton, muscles and CasADi functions), :mod:`.problem` (the optimal-control problem, its
guess and solve), :mod:`.static_comparison` (static optimization on the step's kinematics),
:mod:`.report` (the output directory, figures, ``summary.json``) and :mod:`.command`
(``staticdyn scenario gait2d``).
"""

from staticdyn.scenarios.gait2d.spec import GROUNDS, SEED_MUSCLE_GROUPS, Gait2DSpec

__all__ = ["GROUNDS", "Gait2DSpec", "SEED_MUSCLE_GROUPS"]
