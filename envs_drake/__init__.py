"""Drake worlds of psr-workbench: the only package that imports pydrake.

``models/`` holds our own SDF files (no ``package://drake_models`` downloads).
``inhand`` is the parallel-jaw gripper, marker and table-edge world of paper 000;
the arm + depth camera world of paper 001 comes with its issue.
``requirements.txt`` and ``environment.yaml`` give the software environment of
the rules that use them.
"""
