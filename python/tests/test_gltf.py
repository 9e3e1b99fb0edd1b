"""glTF export from Python: mamm.write_gltf / mamm.format_gltf on the bundled CMU take 01_01.

The file's structure and the client checks are tested in C++ (tests/io/test_gltf_write.cpp) and
through three.js and the Khronos validator (tests/io/gltf_clients.test.mjs); here: the binding's
arguments, that the bytes are the file's, and its errors.
"""
import json
import pathlib
import struct

import pytest

import mamm

CLIP = pathlib.Path(__file__).resolve().parents[2] / "data" / "cmu_01_01_30fps.bvh"


def glb_json(data):
    magic, version, length = struct.unpack_from("<III", data, 0)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
    assert chunk_type == 0x4E4F534A
    return json.loads(data[20:20 + chunk_length])


@pytest.fixture(scope="module")
def clip():
    return mamm.read_bvh(CLIP)


def test_write_gltf_writes_format_gltf_bytes(clip, tmp_path):
    out = tmp_path / "take.glb"
    mamm.write_gltf(out, clip)  # os.PathLike accepted
    data = out.read_bytes()
    assert data == mamm.format_gltf(clip, "glb")
    doc = glb_json(data)
    ends = sum(1 for name in doc["nodes"] if name["name"].endswith("_end"))
    assert len(doc["nodes"]) == clip.joints + ends + 1  # joints, End Sites, the mesh node
    assert [n["name"] for n in doc["nodes"][:clip.joints]] == clip.joint_names
    assert doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]["count"] == clip.frames
    assert doc["asset"]["extras"] == {"metres_per_file_unit": 0.0254 / 0.45, "file_up_axis": "+y"}


def test_gltf_container_embeds_the_buffer(clip, tmp_path):
    out = tmp_path / "take.gltf"
    mamm.write_gltf(str(out), clip)
    doc = json.loads(out.read_text())
    assert doc["buffers"][0]["uri"].startswith("data:application/octet-stream;base64,")
    assert out.read_bytes() == mamm.format_gltf(clip, "gltf")


def test_scale_and_up_are_recorded_and_applied(clip):
    plain = glb_json(mamm.format_gltf(clip))
    forced = glb_json(mamm.format_gltf(clip, "glb", scale=0.01, up="-z"))
    assert forced["asset"]["extras"] == {"metres_per_file_unit": 0.01, "file_up_axis": "-z"}
    # The first joint OFFSET below the root: (x, y, z) -> s * (x, -z, y) for -Z up.
    j = 2
    x, y, z = plain["nodes"][j]["translation"]
    s = 0.01 / (0.0254 / 0.45)
    assert forced["nodes"][j]["translation"] == pytest.approx([s * x, -s * z, s * y], abs=1e-12)
    assert glb_json(mamm.format_gltf(clip, up="auto")) == plain


def test_errors(clip, tmp_path):
    with pytest.raises(mamm.IoError, match=r"take\.bvh: expected a \.glb or \.gltf file name"):
        mamm.write_gltf(tmp_path / "take.bvh", clip)
    assert not (tmp_path / "take.bvh").exists()
    with pytest.raises(mamm.IoError, match="no_such_dir"):
        mamm.write_gltf(tmp_path / "no_such_dir" / "take.glb", clip)
    with pytest.raises(ValueError, match="expected auto, x, y, z"):
        mamm.format_gltf(clip, up="up")
    with pytest.raises(ValueError, match="scale"):
        mamm.format_gltf(clip, scale=0.0)
    with pytest.raises(ValueError, match="container"):
        mamm.format_gltf(clip, "fbx")
    with pytest.raises(TypeError):
        mamm.write_gltf(3, clip)
