"""The running-criteria scenario (seed ``miller_2012_running_optimality.txt``, issue 14;
docs/scenarios/running.md).

Modules, one job each: :mod:`.spec` (the seed's numbers and every choice, ``RunningSpec``),
:mod:`.model` (the base models: gait10dof18musc's Millard muscles converted, its lumbar
actuator and contact; PredSim's contact set), :mod:`.problem` (the model's contact changes,
the three criteria, the optimal-control problem, the synthetic
running guess), :mod:`.solve` (the common guess, then each criterion from it), :mod:`.metrics`
(cost of transport, stride, stance, vasti), :mod:`.static_comparison` (static optimization on
each criterion's kinematics), :mod:`.report` (the output directory) and :mod:`.command`
(``staticdyn scenario running``).
"""

from staticdyn.scenarios.running.spec import CRITERIA, SEED_TABLE, RunningSpec

__all__ = ["CRITERIA", "RunningSpec", "SEED_TABLE"]
