"""Thruster layouts for 6-DOF nanospacecraft control (placeholder, filled below)."""
