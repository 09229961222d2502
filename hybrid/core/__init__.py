"""Foundation layer shared by the MD and SPH engines.

Periodic boxes, neighbour lists, the classic RK4 stepper, block statistics and the
Lyapunov tools live here once.  Nothing in this subpackage imports ``md``, ``sph``,
``coupling`` or the rest of ``hybrid``.
"""
