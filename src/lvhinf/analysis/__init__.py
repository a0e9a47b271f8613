"""Analyses of designed loops: stability margins, at one time and along the flight."""
