"""Matplotlib (and plotly) figures, one module per room.

Functions return a Figure and never call ``show()``.
"""
