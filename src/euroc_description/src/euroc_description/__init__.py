"""The one robot model of the EuRoC C2 reproduction (ROS-free).

Modules: ``robot`` (fixed facts and limits), ``colors``, ``poses``, ``geometry``,
``description`` (the validated public scene description), ``model`` (the kinematic
tree and forward kinematics), ``urdf`` (the URDF generator), ``errors``.
"""

__version__ = "0.1.0"
