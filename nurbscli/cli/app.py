"""The Typer application: one factory for the app and its groups, the commands registered.

Heavy modules (numpy, scipy, matplotlib) are imported inside the commands,
so ``nurbs --help`` and ``nurbs --version`` start fast in shell pipelines.
"""

from __future__ import annotations

from typing import Annotated

import typer

from nurbscli import __version__


def new_app(name: str, help_text: str, completion: bool = False) -> typer.Typer:
    """A Typer app (or command group) with the project's settings; the root app
    offers shell completion (--install-completion, --show-completion)."""
    return typer.Typer(
        name=name,
        help=help_text,
        add_completion=completion,
        no_args_is_help=True,
        rich_markup_mode=None,
        pretty_exceptions_enable=False,
        context_settings={"help_option_names": ["-h", "--help"]},
    )


def _version(value: bool) -> None:
    if value:
        print(f"nurbs {__version__}")
        raise typer.Exit(0)


def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show a full traceback on errors.")
    ] = False,
) -> None:
    """nurbs: smooth, exact, chord-error-bounded trajectories from taught points.

    Stages compose in a pipeline, e.g.
    nurbs fit pts.csv | nurbs interpolate - --robot r.yaml | nurbs plot - -o plots/
    """


def build_app() -> typer.Typer:
    """The ``nurbs`` app with every command."""
    from nurbscli.cli.fit_command import fit
    from nurbscli.cli.interpolate_command import interpolate
    from nurbscli.cli.plot_command import plot
    from nurbscli.cli.report_command import report
    from nurbscli.cli.robot_command import robot_app
    from nurbscli.cli.run_command import run

    app = new_app(
        "nurbs",
        "Trajectory compiler for robot manipulators: waypoints -> cubic NURBS -> servo setpoints -> joints -> plots.",
        completion=True,
    )
    app.callback()(_root)
    app.command("fit", short_help="Waypoints (YAML/CSV) to a cubic NURBS curve file.")(fit)
    app.command("interpolate", short_help="A curve to servo setpoints (CSV), joints with --robot.")(
        interpolate
    )
    app.command("plot", short_help="Setpoints to PNG/SVG plots: path, chord error, feed, joints.")(
        plot
    )
    app.command("run", short_help="Job files to curve, setpoints, summary and plots.")(run)
    app.command("report", short_help="The batch table of finished run folders.")(report)
    app.add_typer(robot_app, name="robot")
    return app
