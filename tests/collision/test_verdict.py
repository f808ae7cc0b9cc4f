"""Hulls as the broad phase, meshes as the verdict: no configuration is called colliding
whose meshes are apart, against an independent mesh model (a plain pin.GeometryModel of the
URDF's exact meshes, no hulls, and pin.computeDistances)."""

import numpy as np
import pytest

from rik_pin import load_robot
from rik_pin.collision import (
    CollisionOptions,
    Verdict,
    check_path,
    collision_model,
    precheck_entries,
)

from .meshes import MeshOracle


@pytest.fixture(scope="module", params=["ur5", "panda"])
def case(request):
    arm = load_robot(request.param)
    model = collision_model(arm)
    assert model.verdict is Verdict.MESH and model.tested == "hulls then meshes"
    hulls = collision_model(arm, verdict=Verdict.HULL)
    rng = np.random.default_rng(7)
    configurations = np.array([arm.random_configuration(rng) for _ in range(60)])
    oracle = MeshOracle(arm, model)
    mesh = np.array([oracle.distances(q) for q in configurations])
    return request.param, arm, model, hulls, configurations, mesh


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_colliding_means_the_meshes_are_within_the_margin(case, margin):
    _, _, model, _, configurations, mesh = case
    nearest = mesh.min(axis=1)
    for q, oracle, row in zip(configurations, nearest, mesh, strict=True):
        distance, pair = model.distance(q, margin)
        assert (distance <= margin) == (oracle <= margin)  # no false alarm, no missed contact
        assert distance <= oracle + 1e-6  # a lower bound of the mesh clearance
        if distance <= margin:  # the reported distance is the mesh's
            assert distance == pytest.approx(row[pair], abs=1e-6)
            assert distance == pytest.approx(oracle, abs=1e-6)
    check = precheck_entries(model, configurations, options=CollisionOptions(margin=margin))
    assert check.colliding.tolist() == (nearest <= margin).tolist()
    assert (nearest <= margin).any() or margin == 0.0  # some contacts are there to confirm


def test_contacts_along_a_path_are_mesh_contacts(case, path_loop):
    """Paths between random configurations, some through one whose meshes touch: each
    contact found along them is a contact of the meshes."""
    _, arm, model, _, configurations, mesh = case
    oracle = MeshOracle(arm, model)
    touching = np.flatnonzero(mesh.min(axis=1) <= 0)
    assert len(touching) > 0
    found = 0
    for k in range(12):
        middle = touching[k % len(touching)] if k % 2 else 3 * k + 1
        loop = path_loop(configurations[[3 * k, middle, 3 * k + 2]])
        result = check_path(model, loop.s, loop.q)
        if result.collides:
            found += 1
            assert oracle.distances(result.contact_q).min() <= 0.0
            assert result.min_distance <= 0.0
    assert found >= 6  # at least every path through a touching configuration


def test_hull_verdict_has_false_alarms_on_ur5(case):
    """The hull-only check calls configurations colliding whose meshes are apart (so the
    tests above fail if the confirmation on meshes is removed)."""
    name, _, model, hulls, configurations, mesh = case
    hull_colliding = np.array([hulls.distance(q)[0] <= 0 for q in configurations])
    mesh_colliding = mesh.min(axis=1) <= 0
    assert not (mesh_colliding & ~hull_colliding).any()  # hulls contain meshes: no misses
    false_alarms = int(np.count_nonzero(hull_colliding & ~mesh_colliding))
    if name == "ur5":
        assert false_alarms >= 1
    before = model.mesh_queries
    for q in configurations[hull_colliding]:
        model.distance(q)
    assert model.mesh_queries > before  # the hull contacts were measured on the meshes


def test_a_copy_confirms_on_its_own_data(case):
    _, _, model, _, configurations, mesh = case
    other = model.copy()
    assert other.mesh_geometry is model.mesh_geometry and other._mesh_data is not model._mesh_data
    for q, row in zip(configurations[:10], mesh[:10], strict=True):
        assert (other.distance(q)[0] <= 0) == (row.min() <= 0)


def test_describe_names_the_verdict(case):
    _, arm, model, hulls, _, _ = case
    assert model.describe()["verdict"] == "mesh"
    assert model.describe()["geometry"] == "hulls then meshes"
    assert hulls.describe()["geometry"] == "hulls" and hulls.mesh_geometry is None
    meshes = collision_model(arm, convex_hulls=False)
    assert meshes.describe()["geometry"] == "meshes" and meshes.verdict is Verdict.MESH
