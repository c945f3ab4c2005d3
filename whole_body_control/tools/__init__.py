"""Applications above the core and the nodes: experiment, studies, report, repair, URDF."""
