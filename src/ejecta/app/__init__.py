"""The application layer: runners, studies, demos and reports.

The only code that writes result folders and draws (through :mod:`ejecta.plotting`); the domain
rooms below it compute and return results, and :mod:`ejecta.cli` only parses and calls here.
See docs/architecture.md for the layers.
"""
