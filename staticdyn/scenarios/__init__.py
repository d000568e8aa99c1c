"""Studies built on the toolkit, one subpackage per seed: its spec (the model and every choice
as data), its problem, its comparison and its report section.

``jump`` — the maximum-height jump of ``max_height_jump.txt`` (:mod:`staticdyn.scenarios.jump`).
``running`` — optimality criteria for running, ``miller_2012_running_optimality.txt``
(:mod:`staticdyn.scenarios.running`).
"""
