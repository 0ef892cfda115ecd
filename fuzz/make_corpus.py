#!/usr/bin/env python3
"""Writes the seed corpus under fuzz/corpus/{gltf,obj,image}/ (run once; the files are committed).

Standard library only. Files named `valid-*` must import successfully (the replay test in
crates/relief-assets/tests/fuzz_corpus.rs asserts it); every other file must give an error or a
warning, never a panic. Run from anywhere: `python3 fuzz/make_corpus.py`.
"""

import base64
import json
import os
import shutil
import struct
import zlib

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")


def write(target, name, data):
    folder = os.path.join(ROOT, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


# ---------------------------------------------------------------- PNG


def png_chunk(kind, payload):
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def png(width, height, color_type, bit_depth, rows, plte=None):
    """rows: list of raw scanline bytes (without the filter byte)."""
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    raw = b"".join(b"\x00" + r for r in rows)
    out = b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr)
    if plte is not None:
        out += png_chunk(b"PLTE", plte)
    return out + png_chunk(b"IDAT", zlib.compress(raw, 9)) + png_chunk(b"IEND", b"")


# 2×2 RGBA: red, green / blue, white. Also the texture every harness puts beside its input as tex.png.
RGBA_2X2 = png(2, 2, 6, 8, [bytes([255, 0, 0, 255, 0, 255, 0, 255]), bytes([0, 0, 255, 255, 255, 255, 255, 128])])
# 4×4 8-bit grey ramp: a height map when used as map_Bump.
GREY_4X4 = png(4, 4, 0, 8, [bytes([16 * (x + y) for x in range(4)]) for y in range(4)])
RGB_1X1 = png(1, 1, 2, 8, [bytes([128, 128, 255])])
GREY16_3X2 = png(3, 2, 0, 16, [struct.pack(">3H", 0, 30000, 65535), struct.pack(">3H", 65535, 1, 2)])

write("image", "valid-rgba-2x2.png", RGBA_2X2)
write("image", "valid-grey-4x4.png", GREY_4X4)
write("image", "valid-grey16-3x2.png", GREY16_3X2)
write("image", "truncated.png", RGBA_2X2[: len(RGBA_2X2) // 2])
# Headers that claim far more texels than the data holds: refused by the decoder's limits.
write("image", "huge-dimensions.png", png(100000, 100000, 6, 8, [b""]))
write("image", "zero-width.png", png(0, 4, 6, 8, [b""] * 4))
write("image", "idat-too-short.png", png(64, 64, 6, 8, [bytes(8)]))
write("image", "not-an-image.png", b"this is not an image, only text\n")
# JPEG start-of-image and a truncated APP0 segment.
write("image", "truncated.jpg", b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01")

# ---------------------------------------------------------------- glTF


def f32(*values):
    return struct.pack("<%df" % len(values), *values)


def u16(*values):
    return struct.pack("<%dH" % len(values), *values)


def data_uri(data, media="application/octet-stream"):
    return "data:%s;base64,%s" % (media, base64.b64encode(data).decode())


def gltf_json(doc):
    return json.dumps(doc, separators=(",", ":"))


TRI_POS = f32(0, 0, 0, 1, 0, 0, 0, 1, 0)
POS_ACCESSOR = {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}
ASSET = {"version": "2.0", "generator": "relief fuzz/make_corpus.py"}


def triangle(accessor=None, buffer=None, extra=None):
    doc = {
        "asset": ASSET,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "triangle", "primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [dict(POS_ACCESSOR, **(accessor or {}))],
        "bufferViews": [{"buffer": 0, "byteLength": len(TRI_POS)}],
        "buffers": [buffer or {"byteLength": len(TRI_POS), "uri": data_uri(TRI_POS)}],
    }
    doc.update(extra or {})
    return gltf_json(doc)


write("gltf", "valid-triangle.gltf", triangle())

# A textured quad: positions, normals, UVs, u16 indices; base colour from the tex.png beside the
# file, normal map from a data-URI PNG.
QUAD = (
    f32(-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0)
    + f32(*([0, 0, 1] * 4))
    + f32(0, 1, 1, 1, 1, 0, 0, 0)
    + u16(0, 1, 2, 0, 2, 3)
)
quad_doc = {
    "asset": ASSET,
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "root", "children": [1], "rotation": [0, 0.7071068, 0, 0.7071068]}, {"mesh": 0, "translation": [0, 1, 0]}],
    "meshes": [{"name": "quad", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
    "materials": [{"name": "bricks", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 1}}],
    "textures": [{"source": 0, "sampler": 0}, {"source": 1}],
    "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33648}],
    "images": [{"uri": "tex.png"}, {"uri": data_uri(RGB_1X1, "image/png")}],
    "accessors": [
        {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
        {"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 0, "byteOffset": 96, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
    ],
    "bufferViews": [{"buffer": 0, "byteLength": 128}, {"buffer": 0, "byteOffset": 128, "byteLength": 12}],
    "buffers": [{"byteLength": len(QUAD), "uri": data_uri(QUAD)}],
}
write("gltf", "valid-textured-quad.gltf", gltf_json(quad_doc))

# Camera, punctual lights, a node hierarchy and an unsupported optional extension (a warning).
scene_doc = json.loads(triangle())
scene_doc["nodes"] = [
    {"name": "model", "mesh": 0, "children": [1, 2], "scale": [2, 2, 2]},
    {"name": "cam", "camera": 0, "translation": [0, 0, 5]},
    {"name": "lamp", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    {"name": "sun", "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], "extensions": {"KHR_lights_punctual": {"light": 0}}},
]
scene_doc["scenes"] = [{"nodes": [0, 3]}]
scene_doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]
scene_doc["extensionsUsed"] = ["KHR_lights_punctual", "EXT_made_up"]
scene_doc["extensions"] = {
    "KHR_lights_punctual": {
        "lights": [
            {"type": "directional", "color": [1, 1, 0.9], "intensity": 2},
            {"type": "spot", "intensity": 40, "range": 10, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
        ]
    }
}
write("gltf", "valid-camera-lights.gltf", gltf_json(scene_doc))

# An image that does not decode costs a texture (a checker and a warning), not the model.
broken_tex = json.loads(triangle())
broken_tex["meshes"][0]["primitives"][0]["material"] = 0
broken_tex["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "emissiveTexture": {"index": 1}}]
broken_tex["textures"] = [{"source": 0}, {"source": 1}]
broken_tex["images"] = [{"uri": data_uri(b"not a png", "image/png")}, {"uri": "missing-file.png"}]
write("gltf", "valid-broken-textures.gltf", gltf_json(broken_tex))


def glb(json_text, bin_data, total_length=None, json_length=None):
    j = json_text.encode()
    j += b" " * (-len(j) % 4)
    b = bin_data + b"\x00" * (-len(bin_data) % 4)
    body = struct.pack("<II", json_length if json_length is not None else len(j), 0x4E4F534A) + j
    body += struct.pack("<II", len(b), 0x004E4942) + b
    length = total_length if total_length is not None else 12 + len(body)
    return b"glTF" + struct.pack("<II", 2, length) + body


# GLB: indexed triangle with the texture PNG in a buffer view of the binary chunk.
GLB_BIN = TRI_POS + u16(0, 1, 2) + b"\x00\x00" + RGBA_2X2
glb_doc = {
    "asset": ASSET,
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1, 0.5, 0.5, 1]}}],
    "textures": [{"source": 0}],
    "images": [{"bufferView": 2, "mimeType": "image/png"}],
    "accessors": [POS_ACCESSOR, {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [
        {"buffer": 0, "byteLength": 36},
        {"buffer": 0, "byteOffset": 36, "byteLength": 6},
        {"buffer": 0, "byteOffset": 44, "byteLength": len(RGBA_2X2)},
    ],
    "buffers": [{"byteLength": len(GLB_BIN)}],
}
VALID_GLB = glb(gltf_json(glb_doc), GLB_BIN)
write("gltf", "valid-textured-triangle.glb", VALID_GLB)
write("gltf", "truncated-half.glb", VALID_GLB[: len(VALID_GLB) // 2])
write("gltf", "glb-json-chunk-overflow.glb", glb(gltf_json(glb_doc), GLB_BIN, json_length=0xFFFFFFF0))
no_bin = bytearray(glb(gltf_json(glb_doc), b""))
write("gltf", "glb-without-bin-chunk.glb", bytes(no_bin[: 20 + struct.unpack("<I", no_bin[12:16])[0]]))

# Broken JSON documents.
write("gltf", "truncated.gltf", triangle()[:200])
write("gltf", "bad-accessor-offset.gltf", triangle(accessor={"byteOffset": 1000}))
write("gltf", "huge-accessor-count.gltf", triangle(accessor={"count": 4000000000}))
write("gltf", "buffer-shorter-than-claimed.gltf", triangle(buffer={"byteLength": 36000000, "uri": data_uri(TRI_POS)}))
write("gltf", "required-extension.gltf", triangle(extra={"extensionsRequired": ["KHR_draco_mesh_compression"], "extensionsUsed": ["KHR_draco_mesh_compression"]}))
write("gltf", "cyclic-nodes.gltf", triangle(extra={"nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}]}))

NAN_POS = f32(float("nan"), 0, 0, 1, float("inf"), 0, 0, 1, 0)
write("gltf", "nan-positions.gltf", triangle(buffer={"byteLength": 36, "uri": data_uri(NAN_POS)}))

# Indices past the last vertex.
IDX = TRI_POS + u16(0, 1, 99)
oob = json.loads(triangle(buffer={"byteLength": len(IDX), "uri": data_uri(IDX)}))
oob["accessors"].append({"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"})
oob["bufferViews"].append({"buffer": 0, "byteOffset": 36, "byteLength": 6})
oob["meshes"][0]["primitives"][0]["indices"] = 1
write("gltf", "out-of-range-indices.gltf", gltf_json(oob))

# Sparse accessor whose indices point past the accessor's count.
SPARSE = TRI_POS + u16(7) + b"\x00\x00" + f32(5, 5, 5)
sparse = json.loads(triangle(buffer={"byteLength": len(SPARSE), "uri": data_uri(SPARSE)}))
sparse["accessors"][0]["sparse"] = {
    "count": 1,
    "indices": {"bufferView": 1, "componentType": 5123},
    "values": {"bufferView": 2},
}
sparse["bufferViews"] += [{"buffer": 0, "byteOffset": 36, "byteLength": 2}, {"buffer": 0, "byteOffset": 40, "byteLength": 12}]
write("gltf", "sparse-index-out-of-range.gltf", gltf_json(sparse))

# ---------------------------------------------------------------- OBJ
# The OBJ harness splits its input at the first line `# --- mtl ---`: before it is the .obj, after it
# (when present) is written beside it as fuzz.mtl. tex.png is always there.

MARK = "# --- mtl ---\n"
write("obj", "valid-triangle.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
write(
    "obj",
    "valid-quad-mtl.obj",
    "mtllib fuzz.mtl\no quad\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    "usemtl bricks\nf 1/1/1 2/2/1 3/3/1 4/4/1\n"
    + MARK
    + "newmtl bricks\nKa 0.1 0.1 0.1\nKd 0.8 0.7 0.6\nKs 0.2 0.2 0.2\nNs 32\nd 0.5\nKe 0 0 0\n"
    "map_Kd -s 2 2 1 tex.png\nmap_Bump -bm 0.5 tex.png\n",
)
write(
    "obj",
    "valid-norm-tr.obj",
    "mtllib fuzz.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\n"
    + MARK
    + "newmtl m\nTr 0.25\nNs 1e30\nnorm C:\\textures\\tex.png\n",
)
write("obj", "valid-missing-mtl.obj", "mtllib nowhere.mtl\nusemtl ghost\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
write("obj", "valid-vertex-colors.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n")
write("obj", "index-out-of-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n")
write("obj", "nan-positions.obj", "v nan 0 0\nv 1 inf 0\nv 0 1 -inf\nf 1 2 3\n")
write("obj", "degenerate.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2\n")
write("obj", "mixed-attributes.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 3\n")
write("obj", "garbage.obj", b"\xff\xfe\x00v 1 2 3\nf \x80\x81 ///\n\x00\x00")
write(
    "obj",
    "garbled-mtl.obj",
    "mtllib fuzz.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    + MARK
    + "Kd 1 1 1\nnewmtl\nnewmtl a\nKd x y z\nd\nmap_Kd -bm\nmap_Bump -o\n\xff\n",
)
