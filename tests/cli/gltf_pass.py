#!/usr/bin/env python3
"""A rigged glTF with extras, PBR textures and (optionally) two skins for chibify, and the check that
chibify's SD output passes them through. Independent of chibi's code (its own GLB reader and writer,
PNG encoder; JSON values compared by Python's json module, so large integers are exact).

  gltf_pass.py make RIG.glb OUT.glb [--two-skins]
      RIG.glb (a skinned human with one primitive) given UVs (a front projection), two materials
      (body: base colour, metallic-roughness and occlusion in one image, a normal map with a scale and
      a sampler of its own, an emissive map with KHR_texture_transform, emissiveFactor,
      KHR_materials_emissive_strength; cloth: KHR_materials_unlit and an extension chibi cannot carry),
      extras on the asset, scene, mesh node, mesh, both primitives, skin, every joint and both
      materials (nested objects, unicode escapes, integers beyond 2^53), an extension on a joint;
      --two-skins: the cloth primitive on a mesh and node of its own, skinned by a second skin of the
      same joints in reverse order (JOINTS_0 remapped, inverse bind matrices reordered)
  gltf_pass.py check IN.glb SD.glb [REF_SD.glb]
      the extras equal (as JSON values), every texture's image bytes, scale, strength, sampler and
      transform equal, the extensions declared, one skin, TANGENT given; with REF_SD.glb (the SD
      output of the same file with one skin) the same positions and joints
"""
import struct
import sys
import zlib

from glb import load, save


def png(r, g, b):  # a 2 x 2 RGB image
    raw = b"".join(b"\0" + bytes([r, g, b]) * 2 for _ in range(2))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 2, 2, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def view_bytes(j, bin_, v):
    view = j["bufferViews"][v]
    return bytes(bin_[view.get("byteOffset", 0):view.get("byteOffset", 0) + view["byteLength"]])


def floats(j, bin_, a):
    acc = j["accessors"][a]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc["type"]]
    b = view_bytes(j, bin_, acc["bufferView"])
    return [struct.unpack_from("<%df" % n, b, 4 * n * e) for e in range(acc["count"])]


def append(j, bin_, data, **view):
    while len(bin_) % 4:
        bin_.append(0)
    j["bufferViews"].append(dict(buffer=0, byteOffset=len(bin_), byteLength=len(data), **view))
    bin_ += data
    return len(j["bufferViews"]) - 1


# extras with what JSON writers get wrong: nesting, escapes, integers beyond 2^53, -0.0, 1E5
def extras(tag):
    return {"tag": tag, "nested": {"list": [1, {"deep": [True, None, "\u00e9\U0001F600\u0001\n\"\\/"]}]},
            "big": 123456789012345678901234567890, "big53": 9007199254740993, "neg": -0.0, "f": 0.1,
            "e": 1e300, "unicode key \u5f20": "\u5f20\u4e09"}


def make(rig, out, two_skins):
    j, bin_ = load(rig)
    mesh = j["meshes"][0]
    prim = mesh["primitives"][0]
    # UVs: a front projection (u along +x, v down the image as glTF has it)
    P = floats(j, bin_, prim["attributes"]["POSITION"])
    x0, y0 = min(p[0] for p in P), min(p[1] for p in P)
    span = max(max(p[0] for p in P) - x0, max(p[1] for p in P) - y0)
    uv = b"".join(struct.pack("<2f", (p[0] - x0) / span, 1 - (p[1] - y0) / span) for p in P)
    j["accessors"].append({"bufferView": append(j, bin_, uv, target=34962), "componentType": 5126,
                           "count": len(P), "type": "VEC2"})
    prim["attributes"]["TEXCOORD_0"] = len(j["accessors"]) - 1
    # two primitives: the first half of the triangles the body, the rest the cloth
    ia = j["accessors"][prim["indices"]]
    fmt = {5123: "H", 5125: "I"}[ia["componentType"]]
    idx = struct.unpack_from("<%d%s" % (ia["count"], fmt), view_bytes(j, bin_, ia["bufferView"]))
    half = len(idx) // 6 * 3
    prims = []
    for part in (idx[:half], idx[half:]):
        data = struct.pack("<%dI" % len(part), *part)
        j["accessors"].append({"bufferView": append(j, bin_, data, target=34963), "componentType": 5125,
                               "count": len(part), "type": "SCALAR"})
        prims.append({"attributes": dict(prim["attributes"]), "indices": len(j["accessors"]) - 1, "mode": 4})
    prims[0]["material"], prims[1]["material"] = 0, 1
    prims[0]["extras"], prims[1]["extras"] = extras("body primitive"), extras("cloth primitive")
    mesh["primitives"] = prims
    mesh["extras"] = extras("mesh")
    # images, samplers, textures, materials
    images = [png(200, 150, 100), png(255, 128, 0), png(128, 128, 255), png(255, 255, 0)]  # base, orm, normal, emissive
    j["images"] = [{"bufferView": append(j, bin_, im), "mimeType": "image/png", "name": n}
                   for im, n in zip(images, ("base.png", "orm.png", "normal.png", "emissive.png"))]
    j["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497},
                     {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648}]
    j["textures"] = [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}, {"source": 2, "sampler": 1},
                     {"source": 3}]
    j["materials"] = [
        {"name": "body", "extras": extras("body"),
         "pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1], "metallicFactor": 0.25, "roughnessFactor": 0.75,
                                  "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}},
         "normalTexture": {"index": 2, "scale": 0.5}, "occlusionTexture": {"index": 1, "strength": 0.75},
         "emissiveTexture": {"index": 3, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "scale": [2, 2]}}},
         "emissiveFactor": [1, 0.5, 0], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.5}}},
        {"name": "cloth", "extras": extras("cloth"),
         "pbrMetallicRoughness": {"baseColorFactor": [0.25, 0.5, 0.625, 1]},
         "extensions": {"KHR_materials_unlit": {}, "EXT_made_up_shading": {"x": 1}}}]
    j["extensionsUsed"] = ["KHR_materials_emissive_strength", "KHR_materials_unlit", "KHR_texture_transform",
                           "EXT_made_up_shading", "VRMC_node_constraint"]
    # extras on the asset, scene, mesh node, skin and every joint; an extension on one joint
    j["asset"]["extras"] = extras("asset")
    j["scenes"][j.get("scene", 0)]["extras"] = extras("scene")
    j["nodes"][0]["extras"] = extras("mesh node")
    skin = j["skins"][0]
    skin["extras"] = extras("skin")
    for k, n in enumerate(skin["joints"]):
        j["nodes"][n]["extras"] = extras("joint " + j["nodes"][n]["name"]) if k % 2 == 0 else {"k": k}
    j["nodes"][skin["joints"][3]]["extensions"] = {"VRMC_node_constraint": {"specVersion": "1.0"}}
    if two_skins:  # the cloth on its own mesh and node, skinned by the joints in reverse order
        joints = skin["joints"]
        rev = list(reversed(joints))
        pos = {n: k for k, n in enumerate(rev)}
        ja = j["accessors"][prim["attributes"]["JOINTS_0"]]
        jfmt = {5121: "B", 5123: "H"}[ja["componentType"]]
        old = struct.unpack_from("<%d%s" % (4 * ja["count"], jfmt), view_bytes(j, bin_, ja["bufferView"]))
        new = [pos[joints[x]] for x in old]
        j["accessors"].append({"bufferView": append(j, bin_, struct.pack("<%d%s" % (len(new), jfmt), *new), target=34962),
                               "componentType": ja["componentType"], "count": ja["count"], "type": "VEC4"})
        prims[1]["attributes"]["JOINTS_0"] = len(j["accessors"]) - 1
        ibm = floats(j, bin_, skin["inverseBindMatrices"])
        data = b"".join(struct.pack("<16f", *ibm[joints.index(n)]) for n in rev)
        j["accessors"].append({"bufferView": append(j, bin_, data), "componentType": 5126, "count": len(rev),
                               "type": "MAT4"})
        j["skins"].append({"joints": rev, "inverseBindMatrices": len(j["accessors"]) - 1})
        j["meshes"].append({"primitives": [prims.pop()]})
        j["nodes"].append({"name": "cloth", "mesh": 1, "skin": 1})
        j["scenes"][j.get("scene", 0)]["nodes"].append(len(j["nodes"]) - 1)
    save(out, j, bin_)
    print("ok: written", out)


def texture(j, bin_, info):
    """What a texture reference gives: its image bytes, sampler and the reference's other members."""
    t = j["textures"][info["index"]]
    s = j["samplers"][t["sampler"]] if "sampler" in t else {}
    s = {"magFilter": s.get("magFilter"), "minFilter": s.get("minFilter"), "wrapS": s.get("wrapS", 10497),
         "wrapT": s.get("wrapT", 10497)}
    rest = {k: v for k, v in info.items() if k != "index"}
    return view_bytes(j, bin_, j["images"][t["source"]]["bufferView"]), s, rest


def check(in_path, sd_path, ref_path=None):
    a, abin = load(in_path)
    b, bbin = load(sd_path)
    # === extras, compared as JSON values
    assert b["asset"].get("extras") == a["asset"]["extras"], "asset"
    assert b["scenes"][b.get("scene", 0)].get("extras") == a["scenes"][a.get("scene", 0)]["extras"], "scene"
    mesh_node = [n for n in b["nodes"] if "mesh" in n]
    assert len(mesh_node) == 1 and mesh_node[0].get("extras") == a["nodes"][0]["extras"], "mesh node"
    assert len(b["meshes"]) == 1 and b["meshes"][0].get("extras") == a["meshes"][0]["extras"], "mesh"
    assert len(b["skins"]) == 1, ("skins", len(b["skins"]))
    assert b["skins"][0].get("extras") == a["skins"][0]["extras"], "skin"
    by_name = {n.get("name"): n for n in a["nodes"]}
    joints = [b["nodes"][k] for k in b["skins"][0]["joints"]]
    assert len(joints) == len(a["skins"][0]["joints"]), "joint count"
    for n in joints:
        assert n.get("extras") == by_name[n["name"]].get("extras"), ("joint", n["name"])
        assert "extensions" not in n, ("joint extensions", n["name"])
    in_prims = [p for m in a["meshes"] for p in m["primitives"]]
    for p in b["meshes"][0]["primitives"]:
        mat = b["materials"][p["material"]]["name"]
        src = [q for q in in_prims if a["materials"][q["material"]]["name"] == mat][0]
        assert p.get("extras") == src["extras"], ("primitive", mat)
        assert "TANGENT" in p["attributes"] and "TEXCOORD_0" in p["attributes"], p["attributes"]
    # === materials: extras, factors, textures (the same image bytes), extensions
    for m in a["materials"]:
        o = [x for x in b["materials"] if x["name"] == m["name"]][0]
        assert o.get("extras") == m["extras"], ("material extras", m["name"])
        pa, pb = m["pbrMetallicRoughness"], o["pbrMetallicRoughness"]
        for k in ("baseColorFactor", "metallicFactor", "roughnessFactor"):
            if k in pa:
                assert pb[k] == pa[k], (m["name"], k, pb[k], pa[k])
        slots = [(pa, pb, "baseColorTexture"), (pa, pb, "metallicRoughnessTexture"), (m, o, "normalTexture"),
                 (m, o, "occlusionTexture"), (m, o, "emissiveTexture")]
        for x, y, key in slots:
            assert (key in x) == (key in y), (m["name"], key)
            if key in x:
                assert texture(a, abin, x[key]) == texture(b, bbin, y[key]), (m["name"], key)
        if "emissiveFactor" in m:
            assert o["emissiveFactor"] == m["emissiveFactor"], (m["name"], "emissiveFactor")
        kept = {k: v for k, v in m.get("extensions", {}).items() if k.startswith("KHR_")}
        assert o.get("extensions", {}) == kept, (m["name"], o.get("extensions"), kept)
    assert sorted(b.get("extensionsUsed", [])) == ["KHR_materials_emissive_strength", "KHR_materials_unlit",
                                                   "KHR_texture_transform"], b.get("extensionsUsed")
    assert "extensionsRequired" not in b
    assert len(b["images"]) == 4, "each image once"
    if ref_path:  # === two skins give what one skin gives
        r, rbin = load(ref_path)
        pb = sorted(floats(b, bbin, b["meshes"][0]["primitives"][0]["attributes"]["POSITION"]))
        pr = sorted(floats(r, rbin, r["meshes"][0]["primitives"][0]["attributes"]["POSITION"]))
        assert len(pb) == len(pr), (len(pb), len(pr))
        d = max(max(abs(x - y) for x, y in zip(p, q)) for p, q in zip(pb, pr))
        assert d < 1e-5, ("the SD mesh of two skins differs from one skin's by", d)
        tb = {n["name"]: n.get("translation") for n in joints}
        tr = {r["nodes"][k]["name"]: r["nodes"][k].get("translation") for k in r["skins"][0]["joints"]}
        assert tb == tr, "joint translations differ"
        print("ok: extras, textures and extensions passed through; two skins give one skin's result (%.1g)" % d)
    else:
        print("ok: extras, textures and extensions passed through")


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "make":
        make(sys.argv[2], sys.argv[3], "--two-skins" in sys.argv[4:])
    elif len(sys.argv) in (4, 5) and sys.argv[1] == "check":
        check(*sys.argv[2:])
    else:
        sys.exit(__doc__)
