"""Figures and reports: take results, write files."""
