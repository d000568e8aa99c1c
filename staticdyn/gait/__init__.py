"""Musculoskeletal gait on top of the generic optimal-control layer (:mod:`staticdyn.ocp`).

- ``elements``: a gait problem's pieces — layout of states and controls, skeletal and
  activation dynamics, goals (tracking, effort, metabolics per distance, ligaments), path and
  endpoint constraints, half-cycle symmetry (A&P 2001 Eqs. 3-6);
- ``mirror``: the one right/left mirror, sign-aware from the model's joint axes;
- ``musculoskeletal``: the node functions (muscles, contact, metabolics) the pieces evaluate;
- ``problems``: the named problems (Moco's 2-D walking examples, ap2001-2d), their options and
  the registry (``REGISTERED``, ``CATALOGUE``) of problems declared in their own modules;
- ``tracking3d``: subject01's 3-D tracking problem (a frozen spec, ``Tracking3DSpec``);
- ``staging``: staged solves (a coarse-mesh or continuation stage first, each stage from the
  previous end point; ``GaitProblem.stages``);
- ``outputs``: what a solution means mechanically (forces, moments, full cycles);
- ``run``: a named problem solved and written as ``staticdyn dynamic`` does.
"""
