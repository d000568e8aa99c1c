"""The sprint vs marathon specialization scenario (seed ``sprint_marathon_specialization.txt``,
issue 16; docs/scenarios/sprint_marathon.md).

Modules, one job each: :mod:`.spec` (the seed's ten simulations and every choice,
``SprintMarathonSpec``), :mod:`.problem` (the two tasks on the running scenario's step and
their metrics), :mod:`.solve` (the common guess, then the ten in order, each from the one it
derives from), :mod:`.report` (the output directory) and :mod:`.command`
(``staticdyn scenario sprint-marathon``).
"""

from staticdyn.scenarios.sprint_marathon.spec import (
    SIMULATIONS,
    TASKS,
    Simulation,
    SprintMarathonSpec,
)

__all__ = ["SIMULATIONS", "Simulation", "SprintMarathonSpec", "TASKS"]
