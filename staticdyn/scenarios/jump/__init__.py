"""The maximum-height jump scenario (seed ``max_height_jump.txt``; docs/scenarios/jump.md).

Modules, one job each: :mod:`.spec` (Tables 1–2 and every choice), :mod:`.model` (the model's
CasADi functions), :mod:`.problem` (the optimal-control problem and its guesses),
:mod:`.simulate` (forward simulation: the seed's hand-set baseline, checks of the optimum),
:mod:`.static_comparison` (static optimization on the jump's motion), :mod:`.report` (the
output directory, figures, ``summary.json``) and :mod:`.command` (``staticdyn scenario jump``).
"""

from staticdyn.scenarios.jump.spec import SEED_MUSCLES, SEED_SEGMENTS, JumpSpec

__all__ = ["JumpSpec", "SEED_MUSCLES", "SEED_SEGMENTS"]
