"""coarse_grain and TimeAverage on small hand-made systems with known answers."""

import numpy as np
import pytest

import granum

BOX = ((-5.0, 0.0, -5.0), (5.0, 2.0, 5.0))
LY = BOX[1][1] - BOX[0][1]
VOLUME = 10.0 * 2.0 * 10.0


def cell_area(f):
    return (f.x[1] - f.x[0]) * (f.z[1] - f.z[0])


def two_particles():
    """Two free particles in contact: P (index 0) and I (index 1)."""
    pos = np.array([[0.45, 1.0, 0.1], [-0.45, 1.2, -0.1]])
    vel = np.zeros((2, 3))
    mass = np.array([1.0, 1.5])
    branch = pos[0] - pos[1]
    n = branch / np.linalg.norm(branch)
    force = 2.0 * n + np.array([0.0, 0.3, 0.1])  # normal + tangential, on P
    contacts = dict(
        contact_p=[0],
        contact_force=[force],
        contact_branch=[branch],
        contact_point=[0.5 * (pos[0] + pos[1])],
        contact_kind=[granum.I_TO_P],
    )
    return pos, vel, mass, force, branch, contacts


def test_single_particle_density_integrates_to_its_mass():
    pos = np.array([[0.3, 1.0, -0.2]])
    f = granum.coarse_grain(pos, np.zeros((1, 3)), [2.5], box=BOX, grid=(100, 100), width=0.8)
    rho = f["density"]
    assert rho.shape == (100, 100) == f.shape
    assert f.x.shape == (100,) and f.z.shape == (100,) and f.y is None
    assert np.all(rho >= 0.0)
    mass = rho.sum() * cell_area(f) * LY
    assert mass == pytest.approx(2.5, rel=2e-3)
    # peak at the particle's grid point
    ix, iz = np.unravel_index(np.argmax(rho), rho.shape)
    assert abs(f.x[ix] - 0.3) < 0.1 and abs(f.z[iz] + 0.2) < 0.1
    # one frame: no standard errors
    assert np.all(np.isnan(f["density_se"]))


def test_single_particle_domain_average_is_exact():
    f = granum.coarse_grain([[0.0, 1.0, 0.0]], [[0.0, 0.5, 0.0]], [2.0], box=BOX, coordinates="O")
    assert f.shape == ()
    assert float(f["density"]) == pytest.approx(2.0 / VOLUME, rel=1e-14)
    assert f["momentum_density"] == pytest.approx([0.0, 1.0 / VOLUME, 0.0], rel=1e-14)
    assert f["velocity"] == pytest.approx([0.0, 0.5, 0.0], rel=1e-14)


def test_contact_stress_integral_is_force_times_branch():
    pos, vel, mass, force, branch, contacts = two_particles()
    expected = np.outer(force, branch)  # first index force, second branch
    # domain average: exact
    f = granum.coarse_grain(pos, vel, mass, box=BOX, coordinates="O", **contacts)
    assert f["contact_stress"].shape == (3, 3)
    np.testing.assert_allclose(f["contact_stress"], expected / VOLUME, rtol=1e-12, atol=1e-15)
    # the x-z grid: the integral over the domain
    g = granum.coarse_grain(pos, vel, mass, box=BOX, grid=(80, 80), **contacts)
    s = g["contact_stress"]
    assert s.shape == (80, 80, 3, 3)
    integral = s.sum(axis=(0, 1)) * cell_area(g) * LY
    np.testing.assert_allclose(integral, expected, rtol=2e-3, atol=2e-3 * np.abs(expected).max())
    # no velocities: no kinetic stress; the stress is the contact stress
    np.testing.assert_allclose(g["kinetic_stress"], 0.0, atol=1e-15)
    np.testing.assert_allclose(g["stress"], s, rtol=1e-12, atol=1e-15)
    # the tangential force makes it non-symmetric
    skew = 0.5 * (expected - expected.T) / VOLUME
    np.testing.assert_allclose(f["skew_stress"], skew, rtol=1e-12, atol=1e-15)
    assert np.abs(skew).max() > 0.0


def test_wall_contact_feeds_the_boundary_force_density():
    pos = np.array([[0.0, 1.0, 0.5]])
    c = np.array([0.0, 1.0, 0.0])  # contact with a wall at z = 0
    force = np.array([0.0, 0.0, 3.0])
    f = granum.coarse_grain(
        pos, np.zeros((1, 3)), [1.0], box=BOX, coordinates="O",
        contact_p=[0], contact_force=[force], contact_branch=[pos[0] - c],
        contact_point=[c], contact_kind=[granum.CONTACT_TO_P],
    )
    np.testing.assert_allclose(f["boundary_force_density"], force / VOLUME, rtol=1e-12)
    np.testing.assert_allclose(f["contact_stress"], np.outer(force, pos[0] - c) / VOLUME, rtol=1e-12, atol=1e-15)


def test_time_average_of_one_frame_equals_the_frame():
    pos, vel, mass, force, branch, contacts = two_particles()
    vel = np.array([[0.1, 0.2, 0.0], [0.0, -0.1, 0.05]])
    one = granum.coarse_grain(pos, vel, mass, box=BOX, grid=(20, 30), time=3.0, **contacts)
    avg = granum.TimeAverage(box=BOX, grid=(20, 30), t0=0.0, t1=10.0, n_blocks=4)
    assert avg.add(3.0, pos, vel, mass, **contacts) is True
    assert avg.n_samples == 1 and avg.block_counts == [0, 1, 0, 0]
    f = avg.fields()
    assert f.names == one.names == granum.FIELD_NAMES
    for name in f.names:
        np.testing.assert_array_equal(f[name], one[name], err_msg=name)


def test_time_average_window_blocks_and_errors():
    avg = granum.TimeAverage(box=BOX, grid=(10, 10), t0=0.0, t1=4.0, n_blocks=4)
    with pytest.raises(RuntimeError, match="no frames"):
        avg.fields()
    rng = np.random.default_rng(1)
    for t in [-1.0, 0.5, 1.5, 2.5, 3.5, 5.0]:
        pos = rng.uniform([-1, 0, -1], [1, 2, 1], size=(5, 3))
        added = avg.add(t, pos, np.zeros((5, 3)), np.ones(5))
        assert added == (0.0 <= t <= 4.0)
    assert avg.n_samples == 4 and avg.block_counts == [1, 1, 1, 1]
    assert avg.window == (0.0, 4.0) and avg.n_blocks == 4
    f = avg.fields()
    assert f.meta["n_samples"] == 4 and f.meta["n_blocks_used"] == 4
    se = f["density_se"]
    assert np.all(np.isfinite(se)) and se.max() > 0.0
    # the mean density still integrates to the (constant) total mass; the
    # kernel reaches past the x-z box only a little
    assert f["density"].sum() * cell_area(f) * LY == pytest.approx(5.0, rel=2e-2)


def test_lucy_kernel_and_fields_mapping():
    f = granum.coarse_grain([[0.0, 1.0, 0.0]], [[0.0, 0.0, 0.0]], [1.0], box=BOX, grid=(50, 50),
                            kernel="lucy", width=2.0)
    assert f.meta["kernel"] == "lucy"
    assert f["density"].sum() * cell_area(f) * LY == pytest.approx(1.0, rel=5e-3)
    assert "density" in f and "density_se" in f and "nope" not in f
    assert len(f) == 2 * len(f.names) == len(f.keys())
    assert f.units["density"] and set(f.to_dict()) >= {"x", "z", "density", "density_se"}
    with pytest.raises(KeyError, match="no field"):
        f["nope"]
    assert not f["density"].flags.writeable


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(positions=np.zeros((2, 2))), r"positions: expected an array of shape \(N, 3\), got shape \(2, 2\)"),
        (dict(velocities=np.zeros((3, 3))), "velocities: has 3 rows, positions has 2"),
        (dict(masses=[1.0, -1.0]), r"masses\[1\] = -1"),
        (dict(masses=[1.0, np.nan]), "masses: value NaN at flat index 1 is not finite"),
        (dict(contact_p=[0]), "missing: contact_force, contact_branch, contact_point, contact_kind"),
        (dict(contact_p=[2], contact_force=[[1, 0, 0]], contact_branch=[[1, 0, 0]],
              contact_point=[[0, 0, 0]], contact_kind=[0]), r"contact_p\[0\] = 2 is not a particle index"),
        (dict(contact_p=[0], contact_force=[[1, 0, 0], [1, 0, 0]], contact_branch=[[1, 0, 0]],
              contact_point=[[0, 0, 0]], contact_kind=[0]), "contact_force: has 2 rows, contact_p has 1"),
        (dict(contact_p=[0], contact_force=[[1, 0, 0]], contact_branch=[[1, 0, 0]],
              contact_point=[[0, 0, 0]], contact_kind=[5]), r"contact_kind\[0\] = 5"),
        (dict(contact_p=[0], contact_force=[[1, 0, 0]], contact_branch=[[1, 0, 0]],
              contact_point=[[0, 0, 0]], contact_kind=[0], contact_normal=[[2, 0, 0]]), "not a unit vector"),
        (dict(grid=(10,)), "grid: coordinates \"XZ\" resolve 2"),
        (dict(coordinates="XY"), "coordinates: \"XY\" is not one of"),
        (dict(kernel="box"), "kernel: \"box\""),
        (dict(box=((0, 0), (1, 1))), r"box: expected an array of shape \(2, 3\)"),
        (dict(width=-1.0), "invalid kernel"),
    ],
)
def test_bad_inputs_are_value_errors_naming_the_argument(kwargs, match):
    args = dict(positions=np.zeros((2, 3)), velocities=np.zeros((2, 3)), masses=[1.0, 1.0],
                box=BOX, grid=(4, 4))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        granum.coarse_grain(args.pop("positions"), args.pop("velocities"), args.pop("masses"), **args)


def test_contact_p_must_be_integers():
    with pytest.raises(TypeError, match="contact_p: expected integers"):
        granum.coarse_grain(np.zeros((1, 3)), np.zeros((1, 3)), [1.0], box=BOX, grid=(4, 4),
                            contact_p=[0.5], contact_force=[[1, 0, 0]], contact_branch=[[1, 0, 0]],
                            contact_point=[[0, 0, 0]], contact_kind=[0])
