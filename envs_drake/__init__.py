"""Drake worlds of psr-workbench: the only package that imports pydrake.

``models/`` holds our own SDF files (no ``package://drake_models`` downloads).
``inhand`` is the parallel-jaw gripper, marker and table-edge world of paper 000;
``wam`` the 7-DoF arm babbling in front of a depth camera of paper 001 (with
``wam_params`` and the numpy-only ``wam_babbling``: motor babbling, cable stretch).
Each world is built from a typed scenario dataclass (``inhand_params.InHandParams``,
``wam_params.WamParams``: Drake's ``MultibodyPlantConfig``, PD gains, contact parameters,
seed); ``plumbing`` holds what the worlds share (``SimulationDiverged``, model paths,
parameter checks, JSON metadata).
``requirements.txt`` and ``environment.yaml`` give the software environment of
the rules that use them.
"""
