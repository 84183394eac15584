"""`armpa mission` commands."""

import typer

app = typer.Typer(help="mission commands.", no_args_is_help=True)
