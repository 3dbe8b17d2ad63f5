"""``rover-kinoplan show SCENARIO --out f.png``: draw a scenario and print its summary."""

from __future__ import annotations

import argparse
import pathlib

from rover_kinoplan.scenario import load_scenario


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``show`` sub-command."""
    p = sub.add_parser('show', help='draw a scenario (terrain, regions, obstacles, start, goal)',
                       description='Hill-shaded terrain, regions (slippery dark, deformable '
                                   'tinted), obstacles with disc covers, start and goal arrows; '
                                   'prints a summary.')
    p.add_argument('scenario', help='scenario file or built-in name (see `scenarios`)')
    p.add_argument('--out', type=pathlib.Path, default=None,
                   help='PNG to write (default: print the summary only)')
    p.add_argument('--dpi', type=int, default=110, help='resolution of the PNG [dots per inch]')
    p.add_argument('--no-covers', action='store_true', help='do not draw the disc covers')
    p.set_defaults(func=run)


def summary_lines(scenario) -> list[str]:
    """Human-readable summary of a loaded scenario."""
    t = scenario.terrain
    s = t.summary()
    ny, nx = s['shape']
    zlo, zhi = s['z_range_m']
    lines = [f'scenario      {scenario.name}: {scenario.description}',
             f'grid          {nx} x {ny} samples, resolution {s["resolution_m"]:g} m, '
             f'{s["size_m"][0]:g} x {s["size_m"][1]:g} m, z {zlo:.2f} .. {zhi:.2f} m']
    for label, (name, count) in s['regions'].items():
        c = t.regions.classes[label]
        kind = 'deformable' if c.deformable else ('slippery' if c.slippery else 'rigid')
        extra = (f', k_s={c.deformable.modulus:g} N/m^3 c_s={c.deformable.damping:g} N*s/m^3'
                 if c.deformable else '')
        lines.append(f'region {label:<6} {name}: {count} cells, mu_s={c.mu_static:g} '
                     f'mu_k={c.mu_kinetic:g}, {kind}{extra}')
    lines.append(f'obstacles     {s["obstacles"]}')
    for n, ob in enumerate(t.obstacles):
        lines.append(f'  [{n}] {ob.shape:<8} area {ob.area:.2f} m^2, height {ob.height:g} m, '
                     f'cover {"/".join(str(len(r)) for _, r in ob.cover.levels)} discs, '
                     f'overhead {ob.cover.area_overhead:.2f}')
    lines.append(f'sphere fit    max gap {s["max_gap_m"] * 100:.2f} cm '
                 f'(radius {s["sphere_radius_m"]:g} m, {t.spheres.oversample}x sampling)')
    st, gl = scenario.start, scenario.goal
    lines.append(f'start         x={st.x:g} y={st.y:g} theta={st.theta:.3f} rad')
    lines.append(f'goal          x={gl.x:g} y={gl.y:g} theta={gl.theta:.3f} rad')
    return lines


def run(args: argparse.Namespace) -> int:
    """Load, print the summary and (with ``--out``) write the picture."""
    sc = load_scenario(args.scenario)
    for line in summary_lines(sc):
        print(line)
    if args.out is not None:
        from rover_kinoplan.plotting import terrain_figure
        fig = terrain_figure(sc, covers=not args.no_covers)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=args.dpi)
        print(f'wrote         {args.out}')
    return 0
