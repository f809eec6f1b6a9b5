"""``python -m ejecta``: the same command line as the ``ejecta`` script."""

from ejecta.cli import app

if __name__ == "__main__":
    app(prog_name="ejecta")
