"""Plants: one file per plant (the arm of eq. 76, the academic plant of eq. 78) and their registry."""
