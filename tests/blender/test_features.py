"""Sharp Features (features.py): a box with its edges marked Sharp scatters with its samples
near the edges exactly on them, a sample at every corner and exact counts; By Angle at 30
degrees finds the same curves (the same bytes, and `capscatter sample --feature-angle 30`'s
bytes); the curves come from the evaluated mesh (an Array modifier's copy keeps its marks);
several surfaces, an exclusion's refinement, the panel's settings, Re-scatter, the command line; a bad angle, no source,
nothing found and a split feature vertex are refused with the scene unchanged."""

import bmesh
import bpy
import numpy as np
import pytest

import capacity_scatter as cs
from capacity_scatter import features as F
from conftest import TOL, cube_object, link, point_data, snapshot
from test_same_samples import cli_samples

COUNT, SEED = 150, 4
ON_CURVE = 1e-9        # relative to the box's size: on the curve up to rounding


def box_object(name, size=2.0, cuts=3, mark=True, location=(0.0, 0.0, 0.0)):
    """A cube of edge ``size`` centred on its origin, each face a (cuts + 1)^2 grid of quads,
    its 12 edges marked Sharp (``mark``) the way Edge > Mark Sharp does (bmesh: smooth off)."""
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=size)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges[:], cuts=cuts, use_grid_fill=True)
    for e in bm.edges:
        if mark and len(e.link_faces) == 2 and \
                e.link_faces[0].normal.dot(e.link_faces[1].normal) < 0.5:
            e.smooth = False
    bm.to_mesh(me)
    bm.free()
    obj = link(bpy.data.objects.new(name, me))
    obj.location = location
    bpy.context.view_layer.update()
    return obj


def box_edges(size=2.0):
    """The 12 edges of the cube [-s/2, s/2]^3 as segments (A, B)."""
    h = size / 2.0
    A, B = [], []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for su in (-h, h):
            for sv in (-h, h):
                a, b = np.zeros(3), np.zeros(3)
                a[axis], b[axis] = -h, h
                a[u] = b[u] = su
                a[v] = b[v] = sv
                A.append(a)
                B.append(b)
    return np.array(A), np.array(B)


def segment_distance(X, A, B):
    D = B - A
    t = np.clip(((X[:, None, :] - A[None]) * D[None]).sum(2) / (D * D).sum(1)[None], 0, 1)
    return np.linalg.norm(X[:, None, :] - (A[None] + t[..., None] * D[None]), axis=2).min(1)


def spy(monkeypatch):
    """Record what native.sample is handed (the mesh's arrays, feature_edges) and returns."""
    seen = []
    sample = cs.native.sample

    def recording(mesh, *args, **kwargs):
        r = sample(mesh, *args, **kwargs)
        seen.append(dict(vertices=mesh.vertices.copy(), triangles=mesh.triangles.copy(),
                         feature_edges=kwargs.get("feature_edges"), result=r))
        return r

    monkeypatch.setattr(cs.native, "sample", recording)
    return seen


def check_on_box(X, size=2.0, centre=(0.0, 0.0, 0.0)):
    """Samples X (frame coordinates, float64) of a box: the 8 corners hold one, every sample
    within 0.3 spacings of an edge lies on it up to rounding, some do. Returns how many."""
    X = np.asarray(X) - np.asarray(centre)
    A, B = box_edges(size)
    d = segment_distance(X, A, B)
    spacing = np.sqrt(2 * 6 * size ** 2 / (np.sqrt(3) * len(X)))
    near = d < 0.3 * spacing
    assert near.sum() >= 8
    assert d[near].max() <= ON_CURVE * size, d[near].max()
    h = size / 2.0
    for c in np.array([[a, b, e] for a in (-h, h) for b in (-h, h) for e in (-h, h)]):
        assert np.linalg.norm(X - c, axis=1).min() <= ON_CURVE * size
    return int(near.sum())


def test_marked_sharp_edges_keep_their_samples(monkeypatch):
    obj = box_object("Box")
    rock = cube_object("Rock")
    seen = spy(monkeypatch)
    pts = cs.scatter(obj, groups=[dict(instance=rock, count=110),
                                  dict(instance=rock, count=40, capacity=2.0)],
                     seed=SEED, tolerance=TOL, feature_sharp=True)
    run = seen[-1]
    E = run["feature_edges"]
    assert E is not None and len(E) == 12 * 4        # each cube edge cut in 4 pieces
    r = run["result"]
    assert np.bincount(r.groups).tolist() == [110, 40]
    on = check_on_box(r.positions)
    # The result holds these samples (in the object's local space, float32).
    p = point_data(pts)["positions"]
    assert len(p) == COUNT
    assert np.abs(np.sort(p, axis=0) - np.sort(r.positions, axis=0)).max() < 1e-6
    st = obj.capacity_scatter
    assert st.use_features and st.feature_sharp and not st.feature_by_angle
    assert not st.feature_boundary
    assert on > 8


def test_by_angle_gives_the_same_curves_and_bytes_as_the_cli(tmp_path, monkeypatch):
    obj = box_object("Box")
    seen = spy(monkeypatch)
    cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL, feature_sharp=True)
    cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL, feature_angle=30)
    sharp, angle = seen
    assert sharp["feature_edges"].tolist() == angle["feature_edges"].tolist()
    assert sharp["result"].positions.tobytes() == angle["result"].positions.tobytes()
    cli = cli_samples(tmp_path, angle["vertices"], angle["triangles"], "-n", COUNT, "--seed",
                      SEED, "--tolerance", repr(TOL), "--feature-angle", 30)
    cli_positions = np.stack([cli["x"], cli["y"], cli["z"]], axis=1)
    assert angle["result"].positions.tobytes() == cli_positions.tobytes()
    st = obj.capacity_scatter
    assert st.feature_by_angle and st.feature_angle == 30.0 and not st.feature_sharp


def test_without_features_the_edges_are_not_kept(monkeypatch):
    """The check above can fail: an ordinary scatter of the box has samples near its edges
    that are not on them."""
    obj = box_object("Box")
    seen = spy(monkeypatch)
    cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL)
    assert seen[-1]["feature_edges"] is None
    with pytest.raises(AssertionError):
        check_on_box(seen[-1]["result"].positions)


def test_curves_come_from_the_evaluated_mesh(monkeypatch):
    """An Array modifier's second box keeps the marks: both boxes' edges and corners."""
    obj = box_object("Boxes", cuts=1)
    mod = obj.modifiers.new("Array", "ARRAY")
    mod.count = 2
    mod.relative_offset_displace = (1.5, 0.0, 0.0)
    bpy.context.view_layer.update()
    seen = spy(monkeypatch)
    cs.scatter(obj, count=2 * COUNT, seed=SEED, tolerance=TOL, feature_sharp=True)
    run = seen[-1]
    assert len(run["feature_edges"]) == 2 * 12 * 2
    X = run["result"].positions
    left = X[:, 0] < 1.5
    check_on_box(X[left])
    check_on_box(X[~left], centre=(3.0, 0.0, 0.0))


def test_several_surfaces_keep_each_ones_curves(monkeypatch):
    a = box_object("BoxA")
    b = box_object("BoxB", location=(5.0, 0.0, 0.0))
    seen = spy(monkeypatch)
    cs.scatter(a, count=2 * COUNT, seed=SEED, tolerance=TOL, feature_sharp=True, surfaces=[b])
    run = seen[-1]
    assert len(run["feature_edges"]) == 2 * 12 * 4
    X = run["result"].positions                      # in a's frame
    first = X[:, 0] < 2.5
    check_on_box(X[first])
    check_on_box(X[~first], centre=(5.0, 0.0, 0.0))
    assert len(cs.api.results(a)) == 2


def test_panel_settings_scatter_and_rescatter_with_features(monkeypatch):
    obj = box_object("Box")
    st = obj.capacity_scatter
    st.count = COUNT
    st.tolerance = TOL
    st.use_features = True
    st.feature_sharp = False
    st.feature_by_angle = True
    st.feature_angle = 30.0
    seen = spy(monkeypatch)
    with bpy.context.temp_override(object=obj, active_object=obj):
        assert bpy.ops.capacity_scatter.scatter() == {"FINISHED"}
        assert not cs.result_info.is_out_of_date(obj)
        check_on_box(seen[-1]["result"].positions)
        assert bpy.ops.capacity_scatter.scatter(warm=True) == {"FINISHED"}
    check_on_box(seen[-1]["result"].positions)
    assert len(seen[-1]["feature_edges"]) == 48
    st.feature_angle = 50.0
    assert cs.result_info.is_out_of_date(obj)
    st.feature_angle = 30.0
    st.feature_boundary = True
    assert cs.result_info.is_out_of_date(obj)


def test_panel_limits_are_the_table():
    prop = bpy.types.Object.bl_rna.properties["capacity_scatter"].fixed_type.properties[
        "feature_angle"]
    assert (prop.hard_min, prop.hard_max) == (F.FEATURE_ANGLE.lo, F.FEATURE_ANGLE.hi)
    assert prop.default == F.FEATURE_ANGLE.default
    assert prop.description == F.FEATURE_ANGLE.description


def _refused(obj, message, **kw):
    calls = []
    before = snapshot()
    with pytest.raises(cs.ScatterError, match=message):
        cs.scatter(obj, count=COUNT, tolerance=TOL, progress=lambda *a: calls.append(a), **kw)
    assert not calls, "refused only after sampling"
    assert snapshot() == before


@pytest.mark.parametrize("kw,message", [
    (dict(feature_angle=200), r"feature_angle must be a number in \[0, 180\] \(got 200\)"),
    (dict(feature_angle=-1), r"feature_angle must be a number in \[0, 180\] \(got -1\)"),
    (dict(feature_angle="sharp"), "feature_angle must be a number, not 'sharp'"),
    (dict(feature_sharp="yes"), "feature_sharp must be True or False"),
])
def test_bad_feature_arguments_are_refused(kw, message):
    obj = box_object("Box")
    cs.scatter(obj, count=COUNT, tolerance=TOL)       # a result that must stay as it is
    _refused(obj, message, **kw)


def test_nothing_found_and_split_vertices_are_refused():
    obj = box_object("Box", mark=False)
    _refused(obj, "Keep on Features: no edge of 'Box' is marked sharp", feature_sharp=True)
    _refused(obj, "no edge of 'Box' is on the open boundary", feature_boundary=True)
    # One density value per face: the box's edge vertices get a copy per face.
    attr = obj.data.attributes.new("faces", "FLOAT", "FACE")
    attr.data.foreach_set("value", np.linspace(0.5, 1.0, len(attr.data)).astype(np.float32))
    _refused(obj, "split into coincident copies", feature_angle=30,
             density=("ATTRIBUTE", "faces"))


def test_the_operator_reports_a_missing_source_and_changes_nothing():
    obj = box_object("Box")
    st = obj.capacity_scatter
    st.count = COUNT
    st.use_features = True
    st.feature_sharp = False
    before = snapshot()
    with bpy.context.temp_override(object=obj, active_object=obj):
        # In background mode an operator's error report is raised as RuntimeError.
        with pytest.raises(RuntimeError, match="Keep on Features is on but no source"):
            bpy.ops.capacity_scatter.scatter()
    assert snapshot() == before


def test_command_line_features(tmp_path, monkeypatch, capsys):
    obj = box_object("Box")
    seen = spy(monkeypatch)
    out = tmp_path / "out.blend"
    status = cs.cli.command(["--object", obj.name, "--count", str(COUNT), "--seed", str(SEED),
                             "--tolerance", repr(TOL), "--feature-sharp", "--feature-angle",
                             "30", "--output", str(out)])
    assert status == 0 and out.is_file()
    assert len(seen[-1]["feature_edges"]) == 48
    check_on_box(seen[-1]["result"].positions)
    never = tmp_path / "never.blend"
    status = cs.cli.command(["--object", obj.name, "--count", "50", "--feature-angle", "200",
                             "--output", str(never)])
    assert status == 2 and not never.exists()
    assert "feature_angle must be a number in [0, 180] (got 200.0)" in capsys.readouterr().err


def test_curves_follow_the_exclusion_refinement(monkeypatch):
    """An exclusion zone at the middle of one box edge refines the triangles there: the
    curves handed to the sampler are the refined mesh's own edges by angle (the same pairs),
    the samples near the edges still lie on them, and none comes within the distance."""
    obj = box_object("Box")
    zone = cube_object("Zone", size=0.02)
    zone.location = (1.0, 1.0, 0.0)              # on the edge x = y = 1
    bpy.context.view_layer.update()
    seen = spy(monkeypatch)
    r_excl = 0.3
    cs.scatter(obj, count=COUNT, seed=SEED, tolerance=TOL, feature_sharp=True,
               exclude=[zone], exclude_distance=r_excl)
    run = seen[-1]
    E = run["feature_edges"]
    assert len(E) > 48 and len(run["triangles"]) > len(obj.data.polygons) * 2
    refined = cs.native.Mesh(run["vertices"], run["triangles"])
    try:
        assert E.tolist() == refined.feature_edges(30.0).tolist()
    finally:
        refined.close()
    X = run["result"].positions
    assert np.linalg.norm(X - [1.0, 1.0, 0.0], axis=1).min() >= r_excl
    A, B = box_edges()
    d = segment_distance(X, A, B)
    spacing = np.sqrt(2 * 24 / (np.sqrt(3) * len(X)))
    near = d < 0.3 * spacing
    assert near.sum() >= 8 and d[near].max() <= ON_CURVE * 2.0
