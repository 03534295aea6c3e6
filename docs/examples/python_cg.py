"""Coarse-grain DEM frames given as NumPy arrays with granum.

The frames here are made up on the spot (a jittered packing of spheres under
a linear contact spring, standing on a flat wall at z = 0, sheared in y), so
that the script runs on its own; in a real workflow they come from any DEM
code, one frame at a time. Run it with `python docs/examples/python_cg.py`.
"""

import numpy as np

import granum

rng = np.random.default_rng(0)
BOX = ((-5.0, 0.0, 0.0), (5.0, 4.0, 8.0))  # x, y (averaged over), z
K_N = 2000.0  # contact stiffness


def frame(t):
    """One frame: free particles and their contacts, oriented as granum wants."""
    # a simple cubic packing of unit spheres, slightly compressed, jittered
    g = np.mgrid[-4.5:5.0:0.98, 0.5:4.0:0.98, 0.49:7.0:0.98].reshape(3, -1).T
    pos = g + rng.normal(scale=0.01, size=g.shape)
    n = len(pos)
    radius = np.full(n, 0.5)
    vel = np.zeros((n, 3))
    vel[:, 1] = 0.05 * pos[:, 0] / 5.0 * (1.0 + 0.1 * np.sin(t))  # a shear flow in y
    mass = np.ones(n)

    # particle-particle contacts (each pair once; P = the first of the pair)
    d = pos[:, None, :] - pos[None, :, :]
    dist = np.linalg.norm(d, axis=-1)
    overlap = radius[:, None] + radius[None, :] - dist
    p, i = np.nonzero(np.triu(overlap > 0.0, k=1))
    branch = pos[p] - pos[i]  # x_P - x_I
    normal = branch / dist[p, i][:, None]  # from I to P
    force = K_N * overlap[p, i][:, None] * normal  # repulsion: force on P along n
    point = pos[i] + normal * (radius[i] - 0.5 * overlap[p, i])[:, None]
    kind = np.full(len(p), granum.I_TO_P)

    # contacts with the flat wall z = 0 (P = the particle, I = the wall)
    w = np.nonzero(pos[:, 2] < radius)[0]
    c = pos[w] * [1.0, 1.0, 0.0]  # contact point on the wall
    wforce = K_N * (radius[w] - pos[w, 2])[:, None] * [0.0, 0.0, 1.0]

    return dict(
        positions=pos,
        velocities=vel,
        masses=mass,
        contact_p=np.concatenate([p, w]),
        contact_force=np.concatenate([force, wforce]),
        contact_branch=np.concatenate([branch, pos[w] - c]),
        contact_point=np.concatenate([point, c]),
        contact_normal=np.concatenate([normal, np.tile([0.0, 0.0, 1.0], (len(w), 1))]),
        contact_kind=np.concatenate([kind, np.full(len(w), granum.CONTACT_TO_P)]),
    )


def main(out="python_cg_fields.npz"):
    # one frame on its own
    f = granum.coarse_grain(**frame(0.0), box=BOX, grid=(20, 16), width=1.0)
    print(f)
    print("mean density in the middle:", f["density"][8:12, 4:12].mean())

    # a time average over frames, with block standard errors
    avg = granum.TimeAverage(box=BOX, grid=(20, 16), t0=0.0, t1=10.0, n_blocks=5)
    for t in np.linspace(0.0, 10.0, 11):
        avg.add(t, **frame(t))
    fields = avg.fields()
    p, p_se = fields["pressure"], fields["pressure_se"]
    print(f"{fields.meta['n_samples']} frames in {fields.meta['n_blocks_used']} blocks")
    print(" z     pressure (x-averaged)   +- block error")
    for iz in range(0, len(fields.z), 3):
        print(f"{fields.z[iz]:4.1f}  {p[:, iz].mean():12.3f}  {p_se[:, iz].mean():10.3f}")
    np.savez(out, **fields.to_dict())
    print(f"fields written to {out}")


if __name__ == "__main__":
    import sys

    main(*sys.argv[1:2])
