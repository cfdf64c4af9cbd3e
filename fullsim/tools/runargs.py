"""Command-line options shared by the tools that read a run directory (underlayer, watch).

A run still going has a checkpoint but no meta.json yet; these tools then need the scene and
the --set values it was started with to rebuild its configuration.
"""


def add_running_run_options(parser):
    """Add RUN [RUN ...], --scene and --set to an argparse parser."""
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--scene", default=None, help="scene of runs still going (no meta.json yet)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="the --set values of those runs")


def scene_config(args):
    """The validated scene of --scene with its --set values, or None when --scene is not given."""
    if not args.scene:
        return None
    from ..scene import load_scene
    return load_scene(args.scene, args.set)
