"""Handshake layer coupling MD and SPH zones (see README, "Coupling")."""
