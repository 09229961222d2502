"""hybrid: atomistic (MD) + continuum (SPH) simulation toolkit after Hoover & Hoover.

This top-level module stays import-light: the foundation layer ``hybrid.core`` is
imported by ``md`` and ``sph`` and must not pull in the CLI, I/O or the engines.
"""

__version__ = "0.2.0"
