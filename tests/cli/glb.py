"""The .glb container for the glTF test scripts (gltf_anim.py, gltf_pass.py), independent of chibi:
load gives the JSON chunk as a value and the binary chunk as a bytearray; save writes them back,
both chunks padded to 4 bytes and the buffer's byteLength set."""
import json
import struct


def load(path):
    b = open(path, "rb").read()
    jlen = struct.unpack("<I", b[12:16])[0]
    return json.loads(b[20:20 + jlen]), bytearray(b[28 + jlen:])


def save(path, j, bin_):
    while len(bin_) % 4:
        bin_.append(0)
    j["buffers"][0]["byteLength"] = len(bin_)
    t = json.dumps(j, separators=(",", ":"), ensure_ascii=True).encode()
    t += b" " * (-len(t) % 4)
    open(path, "wb").write(b"glTF" + struct.pack("<II", 2, 28 + len(t) + len(bin_)) + struct.pack("<I", len(t)) +
                           b"JSON" + t + struct.pack("<I", len(bin_)) + b"BIN\0" + bytes(bin_))
