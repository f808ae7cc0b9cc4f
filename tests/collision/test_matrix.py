"""The sampled collision matrix of an arm without an SRDF.

What it guarantees, tested exactly against an independent mesh model over the same draws:
a pair set aside as *never* is apart on the meshes in every one of the N samples, a pair
set aside as *always* touches in every one, and every kept pair was seen both ways. What it
does not guarantee is that a *never* pair cannot touch elsewhere (a contact region of the
joint box smaller than about 3/N of it is likely missed); tested here: over 200 other random
configurations, no pair the default matrix set aside touches on the ur5 or the panda.
"""

import numpy as np
import pytest

from rik_pin import load_robot, load_urdf
from rik_pin.collision import CollisionSpec, MatrixOptions, Verdict, collision_model
from rik_pin.errors import InvalidOptionError

from .meshes import MeshOracle


def object_pairs(model) -> list[tuple[str, str]]:
    names = [o.name for o in model.geometry.geometryObjects]
    return [(names[p.first], names[p.second]) for p in model.geometry.collisionPairs]


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    return load_robot(request.param)


def test_set_aside_pairs_are_never_or_always_in_contact_in_the_samples(arm):
    options = MatrixOptions(samples=120, seed=3)
    everything = collision_model(arm, use_srdf=False, matrix=MatrixOptions(samples=0))
    model = collision_model(arm, use_srdf=False, matrix=options)
    assert model.srdf is None and model.matrix is not None
    matrix = model.matrix
    assert matrix.samples == 120 and matrix.pairs == everything.self_pairs
    assert model.self_pairs == everything.self_pairs - matrix.set_aside
    assert model.removed["sampled_never"] == len(matrix.never) > 0
    assert model.removed["sampled_always"] == len(matrix.always)
    # the same draws, on an independent model of the exact meshes
    oracle = MeshOracle(arm, everything)
    rng = np.random.default_rng(options.seed)
    distances = np.array([oracle.distances(arm.random_configuration(rng)) for _ in range(120)])
    contact = distances <= 0.0
    kept = set(object_pairs(model))
    pairs = object_pairs(everything)
    for k, pair in enumerate(pairs):
        if pair in kept:
            assert contact[:, k].any() and not contact[:, k].all(), pair
        else:
            assert not contact[:, k].any() or contact[:, k].all(), pair
    never = [everything.pair_names[k] for k in range(len(pairs)) if not contact[:, k].any()]
    assert sorted(matrix.never) == sorted(never)


def test_no_set_aside_pair_touches_in_other_samples(arm):
    model = collision_model(arm, use_srdf=False)  # the default matrix: 2000 samples, seed 0
    assert model.matrix is not None and model.matrix.samples == 2000
    everything = collision_model(arm, use_srdf=False, matrix=MatrixOptions(samples=0))
    kept = set(object_pairs(model))
    aside = [k for k, pair in enumerate(object_pairs(everything)) if pair not in kept]
    assert len(aside) == model.matrix.set_aside > 0
    oracle = MeshOracle(arm, everything)
    rng = np.random.default_rng(20260101)  # not the matrix's draws
    touched = 0
    for _ in range(200):
        distances = oracle.distances(arm.random_configuration(rng))
        touched += int(np.count_nonzero(distances[aside] <= 0.0))
    assert touched == 0


def test_the_matrix_is_recorded_noted_and_cached(arm):
    first = collision_model(arm, use_srdf=False, matrix=MatrixOptions(samples=300, seed=5))
    again = collision_model(arm, use_srdf=False, matrix=MatrixOptions(samples=300, seed=5))
    assert object_pairs(again) == object_pairs(first)
    assert first.matrix is not None and again.matrix is not None
    assert again.matrix == first.matrix and again.matrix.seconds == 0.0  # from the cache
    record = first.describe()["sampled_matrix"]
    assert record["samples"] == 300 and record["seed"] == 5
    assert len(record["never"]) + len(record["always"]) == first.matrix.set_aside
    (note,) = first.notes
    assert "sampled collision matrix" in note and "heuristic" in note and "300" in note
    assert first.describe()["notes"] == [note]
    # with the robot's SRDF there is no matrix; samples=0 keeps every pair
    with_srdf = collision_model(arm)
    assert with_srdf.matrix is None and with_srdf.notes == ()
    assert with_srdf.describe()["sampled_matrix"] is None
    off = collision_model(arm, use_srdf=False, matrix=MatrixOptions(samples=0))
    assert off.matrix is None and off.self_pairs > first.self_pairs


BOXES = """<robot name="boxes">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.15"/>
    <geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <link name="l2"><collision><geometry><box size="0.3 0.3 0.3"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0.3 0 0"/>
    <geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_pairs_always_in_contact_are_set_aside(tmp_path):
    """base and l2 overlap whatever the joints (l2's box turns about the axis through both
    centres); l3 stays a metre above base and l1; l1 and l3's neighbours are adjacent."""
    urdf = tmp_path / "boxes.urdf"
    urdf.write_text(BOXES)
    arm = load_urdf(urdf, frame="l3", check_redundancy=False)
    model = collision_model(arm, matrix=MatrixOptions(samples=200, seed=1))
    assert model.srdf is None and model.matrix is not None
    assert model.matrix.always == (("base", "l2"),)
    assert sorted(model.matrix.never) == [("base", "l3"), ("l1", "l3")]
    assert model.self_pairs == 0 and model.removed["adjacent"] == 3


def test_options_are_checked_and_recorded():
    with pytest.raises(InvalidOptionError, match="samples"):
        MatrixOptions(samples=-1)
    with pytest.raises(InvalidOptionError, match="seed"):
        MatrixOptions(seed=1.5)  # type: ignore[arg-type]
    record = CollisionSpec(verdict=Verdict.HULL, matrix=MatrixOptions(500, 2)).to_dict()
    assert record["verdict"] == "hull" and record["matrix_samples"] == 500
    assert record["matrix_seed"] == 2
    assert CollisionSpec().verdict is Verdict.MESH
