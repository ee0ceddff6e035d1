"""The ``twosphere`` command line (subcommands are added by the CLI issue)."""

from __future__ import annotations

import click

from . import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="twosphere")
def main() -> None:
    """Mean swimming velocity of a two-sphere swimmer (Felderhof, arXiv 2206.05272).

    \b
    Example:
      twosphere --version
    """


if __name__ == "__main__":
    main()
