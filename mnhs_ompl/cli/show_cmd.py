"""``mnhs show WORLD -o FILE.png``: draw a world, its C-space obstacles and optionally the cell map."""
from __future__ import annotations

import argparse


def add_parser(sub) -> None:
    p = sub.add_parser("show", help="draw a world (obstacles, C-space, start, goal, optional cell map)")
    p.add_argument("world", help="bundled world name or world file")
    p.add_argument("-o", "--output", required=True, help="PNG file to write")
    p.add_argument("--cells", type=int, metavar="CHUNK", help="also draw the initial cell map of CHUNK cells, "
                   "shaded by grayness")
    p.add_argument("--query", type=int, default=None, help="Moving AI scenario query to take start/goal from")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mnhs_ompl.cells import CellMap
    from mnhs_ompl.cli.options import check_output_file
    from mnhs_ompl.errors import MnhsError
    from mnhs_ompl.draw import save, world_figure
    from mnhs_ompl.worlds import load_world

    if args.cells is not None and args.cells < 1:
        raise MnhsError(f"--cells must be a positive chunk size, got {args.cells}")
    check_output_file(args.output, suffix=".png")
    world = load_world(args.world, query=args.query)
    cells = CellMap(world.cspace, args.cells) if args.cells else None
    title = f"{world.name}: {world.nx}x{world.ny} cells, {len(world.obstacles)} obstacles"
    if cells is not None:
        title += f", {cells.n_leaves} cells of {args.cells}"
    fig, _ = world_figure(world, cells=cells, title=title)
    path = save(fig, args.output)
    notes = []
    for which, pose in (("start", world.start), ("goal", world.goal)):
        if not world.cspace.is_free_point(pose.x, pose.y):
            notes.append(f"{which} is in collision")
    print(f"wrote {path}" + (f" ({'; '.join(notes)})" if notes else ""))
    return 0
