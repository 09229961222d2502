"""Smoothed-particle hydrodynamics engine after Hoover & Hoover (sections 3, 4, 6, 7)."""
