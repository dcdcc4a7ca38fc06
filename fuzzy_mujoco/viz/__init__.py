"""Seeing runs: rerun streams, the 3D scene and blueprint, and matplotlib figures."""
