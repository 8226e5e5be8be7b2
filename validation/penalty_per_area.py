#!/usr/bin/env python3
"""The contact penalty of an EOS file's mesh as a stiffness per unit area of interface (Pa/m),
the unit of ``contact.interface_stiffness``: what rough layer a given ``penalty_scale`` amounts
to on that mesh, and how it changes with h (the layer's k_n does not).

Per surface node, 2 k_node / A_node: k_node the penalty (contact/setup.py, before the
stable-step cap), A_node its tributary area, 2 for the two sides' springs at an interface.

    python validation/penalty_per_area.py sand_L24.h5 sand_L32.h5 --penalty-scale 0.1,4
"""

import argparse
import sys
from pathlib import Path

import numpy as np

# the checkout's porous_eos, also when another version is installed
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from porous_eos.errors import UserError  # noqa: E402
from porous_eos.fem.contact.setup import face_stiffness, node_areas, node_stiffness  # noqa: E402
from porous_eos.meshing.export import read_mesh  # noqa: E402
from porous_eos.table import read_tables  # noqa: E402


def per_area(path, penalty_scale):
    """(elements per box, the per-node 2 k / A in Pa/m) of the mesh in EOS file ``path``, its
    surface and owner tets as GrainContact.from_mesh takes them."""
    mesh = read_mesh(path)
    bulk = read_tables(path).bulk_modulus
    surface = mesh.outward_surface(mesh.nodes)
    k_face = face_stiffness(mesh.nodes, surface, mesh.tets[mesh.surface_owners()], bulk,
                            penalty_scale)
    k_node = node_stiffness(surface, k_face, len(mesh.nodes))
    area = node_areas(mesh.nodes, surface, len(mesh.nodes))
    on = area > 0
    return int(mesh.quality["elements_per_box"]), 2.0 * k_node[on] / area[on]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", help="EOS files (.h5) holding their mesh")
    parser.add_argument("--penalty-scale", default="4", help="comma-separated values")
    args = parser.parse_args(argv)
    print("| mesh | penalty_scale | per-area stiffness, median (10-90 %) (Pa/m) |")
    print("|---|---|---|")
    for path in args.files:
        for scale in (float(s) for s in args.penalty_scale.split(",")):
            try:
                n_box, k = per_area(path, scale)
            except UserError as exc:     # e.g. a study's file, which keeps no mesh
                print(f"Error: {exc}", file=sys.stderr)
                return 2
            lo, mid, hi = np.percentile(k, [10, 50, 90])
            print(f"| L/{n_box} ({Path(path).name}) | {scale:g} | {mid:.3g} ({lo:.3g}-{hi:.3g}) |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
