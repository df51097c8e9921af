"""Drake worlds of psr-workbench: the only package that imports pydrake.

``models/`` holds our own SDF/URDF files (no ``package://drake_models`` downloads).
The in-hand gripper world (paper 000) and the arm + depth camera world (paper 001)
land here with their issues; ``requirements.txt`` and ``environment.yaml`` give the
software environment of the rules that use them.
"""
