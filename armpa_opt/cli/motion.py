"""`armpa motion` commands."""

import typer

app = typer.Typer(help="motion commands.", no_args_is_help=True)
