"""Equation-of-state workflows: single isokinetic state points and fitted tables."""
