"""armpa_opt: mission-motion planning of autonomous underwater vehicles.

Implements the Augmented Reactive Mission-Motion Planning Architecture (ARMPA):
a mission layer (task routing on an operation network), a motion layer
(B-spline paths through currents, coastline and obstacles), the Synchron
closed loop that runs both, and exact-solver baselines for each layer.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
