"""Particle networks of deformable regions (paper §2.1, docs/DESIGN.md §3).

Every sphere of a deformable cell becomes a particle at the sphere centre.  Particles are
joined to their 8 neighbours (4 axial + 4 diagonal; the diagonals give the lattice shear
stiffness a 4-neighbour square lattice lacks) inside the same deformable region class, and each
is tied to its rest position by an anchor spring-damper.

Stiffness derivation from the region's single ``stiffness`` value k [N/m]:

- anchor stiffness = k, anchor damping = c (the region's ``damping``) for every particle;
- edge stiffness = k * r / L and edge damping = c * r / L for an edge of rest length L at grid
  resolution r (axial edges get k, diagonals k/sqrt(2): the usual length scaling of a lattice
  of equal material).

At rest the edges lie (nearly) in the surface plane without pretension, so for a small vertical
push they contribute no first-order vertical stiffness: the static sinkage of one particle
loaded by a vertical force F is F / k, and a wheel load W spread over n particles sinks about
W / (n k).  ``rest`` is the unloaded equilibrium: the physics applies gravity m*g to every
particle and a constant anchor pre-load of m*g upward, so the unloaded network stays at rest.
"""

from __future__ import annotations

import math

import numpy as np

from rover_kinoplan.terrain.regions import RegionTable
from rover_kinoplan.terrain.spheres import SphereModel

#: neighbour offsets (di, dj) visited once per pair: right, up, up-right, up-left
_OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1))


class ParticleNetwork:
    """Particles and spring-damper connectors of all deformable cells.

    :param sphere_index: (p,) int64 sphere index of each particle
    :param particle_of_sphere: (ny*nx,) int64 particle index of each sphere, -1 = rigid
    :param rest: (p, 3) rest (equilibrium) positions [m]
    :param mass: (p,) particle masses [kg]
    :param anchor_stiffness: (p,) [N/m]
    :param anchor_damping: (p,) [N*s/m]
    :param edges: (e, 2) int64 particle index pairs
    :param edge_rest: (e,) rest lengths [m]
    :param edge_stiffness: (e,) [N/m]
    :param edge_damping: (e,) [N*s/m]
    """

    def __init__(self, sphere_index, particle_of_sphere, rest, mass, anchor_stiffness,
                 anchor_damping, edges, edge_rest, edge_stiffness, edge_damping):
        self.sphere_index = sphere_index
        self.particle_of_sphere = particle_of_sphere
        self.rest = rest
        self.mass = mass
        self.anchor_stiffness = anchor_stiffness
        self.anchor_damping = anchor_damping
        self.edges = edges
        self.edge_rest = edge_rest
        self.edge_stiffness = edge_stiffness
        self.edge_damping = edge_damping
        for arr in vars(self).values():
            arr.setflags(write=False)

    def __len__(self) -> int:
        return len(self.sphere_index)

    @property
    def n_edges(self) -> int:
        """Number of connectors e."""
        return len(self.edges)


def build_particles(regions: RegionTable, spheres: SphereModel,
                    resolution: float) -> ParticleNetwork:
    """Turn the spheres of deformable cells into a particle network.

    :param regions: region table (labels and classes)
    :param spheres: the sphere model (centres are the particle rest positions)
    :param resolution: grid resolution r [m], the reference length of edge stiffness
    :return: the network (empty arrays when no cell is deformable)
    """
    ny, nx = regions.labels.shape
    mask = regions.deformable_mask & spheres.valid.reshape(ny, nx)
    sphere_index = np.flatnonzero(mask.reshape(-1)).astype(np.int64)
    particle_of_sphere = np.full(ny * nx, -1, dtype=np.int64)
    particle_of_sphere[sphere_index] = np.arange(len(sphere_index))
    labels = regions.labels.reshape(-1)[sphere_index]
    stiff = np.array([regions.classes[int(l)].deformable.stiffness for l in labels])
    damp = np.array([regions.classes[int(l)].deformable.damping for l in labels])
    mass = np.array([regions.classes[int(l)].deformable.particle_mass for l in labels])
    rest = spheres.centers[sphere_index].copy()

    pairs, planar = [], []
    for di, dj in _OFFSETS:
        sl_a = (slice(max(0, -di), ny - max(0, di)), slice(max(0, -dj), nx - max(0, dj)))
        sl_b = (slice(max(0, di), ny - max(0, -di)), slice(max(0, dj), nx - max(0, -dj)))
        same = np.zeros_like(mask)
        same[sl_a] = mask[sl_a] & mask[sl_b] & (regions.labels[sl_a] == regions.labels[sl_b])
        ia, ja = np.nonzero(same)
        ka = ia * nx + ja
        kb = (ia + di) * nx + (ja + dj)
        pairs.append(np.stack([particle_of_sphere[ka], particle_of_sphere[kb]], axis=1))
        planar.append(np.full(len(ka), resolution * math.hypot(di, dj)))
    edges = np.concatenate(pairs).astype(np.int64)
    planar_len = np.concatenate(planar)
    edge_rest = np.linalg.norm(rest[edges[:, 1]] - rest[edges[:, 0]], axis=1)
    # the planar lattice spacing (r or r*sqrt2), not the relief, sets the stiffness scaling
    scale = resolution / planar_len
    edge_stiffness = stiff[edges[:, 0]] * scale
    edge_damping = damp[edges[:, 0]] * scale
    return ParticleNetwork(sphere_index, particle_of_sphere, rest, mass.astype(np.float64),
                           stiff.astype(np.float64), damp.astype(np.float64), edges, edge_rest,
                           edge_stiffness, edge_damping)
