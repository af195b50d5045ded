#!/usr/bin/env python3
"""Write the committed seed corpora of the fuzz targets into fuzz/seeds/<target>/.

Every seed comes from the repository itself: the inputs of its own tests (URDF and MJCF strings in
objects/src/urdf.rs, tests/tests/*.rs), the shipped weights' metadata, the robot's MJCF. Run from
the repository root: `python3 fuzz/make_seeds.py`. Seeds that need a built binary (the embedded
default scene, `flowbot config`) are added by the README's commands instead.
"""
import json
import re
import struct
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SEEDS = ROOT / "fuzz" / "seeds"


def write(target, name, data):
    d = SEEDS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def raw_strings(path, start):
    """Rust raw strings r#"...."# of a source file that begin with `start`."""
    text = (ROOT / path).read_text()
    return [m for m in re.findall(r'r#"(.*?)"#', text, re.S) if m.lstrip().startswith(start)]


def safetensors(tensors, metadata):
    """A safetensors file: tensors = [(name, shape, values)], all F32, sorted by name."""
    header, data = {}, b""
    if metadata is not None:
        header["__metadata__"] = metadata
    for name, shape, values in sorted(tensors):
        b = struct.pack(f"<{len(values)}f", *values)
        header[name] = {"dtype": "F32", "shape": shape, "data_offsets": [len(data), len(data) + len(b)]}
        data += b
    head = json.dumps(header, separators=(",", ":")).encode()
    head += b" " * (-len(head) % 8)
    return struct.pack("<Q", len(head)) + head + data


def network(cfg):
    """(name, shape) of every parameter of FlowProjNet (controller/flowprojnet/src/model.rs)."""
    out = []

    def dense(name, d_in, d_out, bias):
        out.append((f"{name}.weight", [d_in, d_out]))
        if bias:
            out.append((f"{name}.bias", [d_out]))

    def mlp(name, d, widths):
        for i, w in enumerate(widths):
            dense(f"{name}.{i}", d, w, True)
            d = w

    def split(name, a, c_a, b, c_b, widths):
        dense(f"{name}.{a}", c_a, widths[0], True)
        dense(f"{name}.{b}", c_b, widths[0], False)
        mlp(f"{name}.mlp", widths[0], widths[1:])

    def head(name, d, hidden, d_out):
        mlp(name, d, hidden)
        dense(f"{name}.{len(hidden)}", hidden[-1] if hidden else d, d_out, True)

    last = lambda w: w[-1]
    c1, c2, c3 = last(cfg["sa1"]["widths"]), last(cfg["sa2"]["widths"]), last(cfg["global_widths"])
    f3, f2, f1 = last(cfg["fp3_widths"]), last(cfg["fp2_widths"]), last(cfg["fp1_widths"])
    split("sa1", "rel", 3, "feat", 1, cfg["sa1"]["widths"])
    split("sa2", "rel", 3, "feat", c1, cfg["sa2"]["widths"])
    split("global", "rel", 3, "feat", c2, cfg["global_widths"])
    split("fp3", "coarse", c3, "skip", c2, cfg["fp3_widths"])
    split("fp2", "coarse", f3, "skip", c1, cfg["fp2_widths"])
    split("fp1", "coarse", f2, "skip", 4, cfg["fp1_widths"])
    head("head", f1, cfg["head_widths"], 6)
    head("class_head", c3, cfg["class_widths"], 2)
    return out


def weights_seeds():
    tiny = {
        "num_points": 8, "centre": "cloud",
        "sa1": {"ratio": 0.5, "radius_m": 0.3, "neighbours": 2, "widths": [2, 3]},
        "sa2": {"ratio": 0.5, "radius_m": 0.6, "neighbours": 2, "widths": [3]},
        "global_widths": [2], "fp3_widths": [2], "fp2_widths": [2], "fp1_widths": [2],
        "head_widths": [2], "class_widths": [],
    }
    params = network(tiny)
    tensors = []
    for k, (name, shape) in enumerate(params):
        n = 1
        for d in shape:
            n *= d
        tensors.append((name, shape, [((k * 7 + i) % 11 - 5) / 10 for i in range(n)]))
    meta = {"format": "flowprojnet-v1", "model_config": json.dumps(tiny, separators=(",", ":"))}
    write("weights_metadata", "tiny.safetensors", safetensors(tensors, meta))
    ids = {name: 1000 + k for k, (name, _) in enumerate(params)}
    meta_ids = dict(meta, param_ids=json.dumps(ids, separators=(",", ":")))
    write("weights_metadata", "tiny-param-ids.safetensors", safetensors(tensors, meta_ids))
    # The shipped weights' metadata (the default configuration) without tensors: reaches the
    # configuration checks and the network build, then "missing tensor".
    shipped = (ROOT / "controller/flowprojnet/weights/flowprojnet.safetensors").read_bytes()
    n = struct.unpack("<Q", shipped[:8])[0]
    shipped_meta = json.loads(shipped[8:8 + n])["__metadata__"]
    write("weights_metadata", "shipped-metadata-no-tensors.safetensors", safetensors([], shipped_meta))


def weights_regressions():
    """Inputs that aborted or were accepted before issue 28's fixes (kept beside the fuzzers'
    crashers in fuzz/regressions/weights_metadata/; tests/fuzz_regressions.rs expects an Err)."""
    d = ROOT / "fuzz" / "regressions" / "weights_metadata"
    d.mkdir(parents=True, exist_ok=True)
    tiny = (SEEDS / "weights_metadata" / "tiny.safetensors").read_bytes()
    n = struct.unpack("<Q", tiny[:8])[0]
    header, data = json.loads(tiny[8:8 + n]), tiny[8 + n:]

    def emit(name, edit):
        h = json.loads(json.dumps(header))
        edit(h)
        head = json.dumps(h, separators=(",", ":")).encode()
        (d / name).write_bytes(struct.pack("<Q", len(head)) + head + data)

    def config(edit):
        def f(h):
            c = json.loads(h["__metadata__"]["model_config"])
            edit(c)
            h["__metadata__"]["model_config"] = json.dumps(c)
        return f

    emit("issue28-width-1e12.safetensors", config(lambda c: c["sa1"]["widths"].__setitem__(0, 10**12)))
    emit("issue28-global-width-1e12.safetensors", config(lambda c: c.__setitem__("global_widths", [10**12])))
    emit("issue28-layers-4096x16.safetensors", config(lambda c: c.__setitem__("fp1_widths", [4096] * 16)))
    emit("issue28-unknown-config-field.safetensors", config(lambda c: c.__setitem__("dropout", 0.5)))
    emit("issue28-unknown-format.safetensors", lambda h: h["__metadata__"].__setitem__("format", "flowprojnet-v2"))
    emit("issue28-offsets-beyond-data.safetensors",
         lambda h: h["sa1.rel.weight"].__setitem__("data_offsets", [h["sa1.rel.weight"]["data_offsets"][0], 2**40]))


def urdf_seeds():
    strings = raw_strings("objects/src/urdf.rs", "<robot") + raw_strings(
        "tests/tests/byo_object.rs", "<robot")
    for k, s in enumerate(strings):
        write("urdf", f"test-{k}.urdf", s)


def mjcf_seeds():
    box = raw_strings("tests/tests/bad_input.rs", "<mujoco")[0]
    write("mjcf_object", "box.xml", box.replace("MESH", "").replace("GEOM", ""))
    # MJCF_CHEST of tests/tests/byo_object.rs, renamed to the target's root body and part.
    chest = raw_strings("tests/tests/byo_object.rs", "<mujoco")[0]
    write("mjcf_object", "chest.xml", chest.replace("chest/lid_hinge", "box/hinge")
          .replace("chest/lid", "box/lid").replace('"chest"', '"box"').replace("chest/", "box/"))
    write("mjcf_object", "sawyer.xml", (ROOT / "robots/sawyer/sawyer.xml").read_text())


def scene_seeds():
    # The object kinds as the documentation shows them (twin/src/config.rs), and snippets of the
    # repository's tests (the default scene itself comes from `flowbot config`, README).
    write("scene_toml", "object-urdf.toml", """[object]
kind = "urdf"
path = "partnet/7310/mobility.urdf"
joint = "joint_0"
part = "door"
name = "object"
scale = 1.0
[object.pose]
position_m = [1.02, -0.61, 0.35]
yaw_rad = -0.6
[task]
part = "door"
""")
    write("scene_toml", "object-mjcf.toml", """[object]
kind = "mjcf"
path = "object.xml"
root_body = "box"
[[object.parts]]
name = "lid"
body = "box/lid"
joint = "box/hinge"
[task]
part = "lid"
""")
    write("scene_toml", "object-benchmark.toml", """[object]
kind = "benchmark"
id = "microwave-0007"
""")
    for k, m in enumerate(re.findall(r'\("(\[[a-z_.]+\]\\n(?:[^"\\]|\\.)*)"', (ROOT / "tests/tests/bad_input.rs").read_text())):
        write("scene_toml", f"bad-input-{k}.toml", m.encode().decode("unicode_escape"))


def results_seeds():
    # A row as `eval` writes it (tools/src/commands/eval.rs `Row`), and the shapes of the
    # results log's own tests (tools/src/results_log.rs): whole, missing newline, torn.
    row = {
        "part": "door", "policy": "flowbot", "seed": 3, "normalized_distance": 0.04,
        "success": True, "sim_time_s": 12.5, "wall_time_s": 3.2, "replans": 4, "regrasps": 0,
        "stall_recoveries": 1, "ee_path_length_m": 1.7, "part_velocity_sign_changes": 2,
        "peak_force_n": 35.0, "limit_violations": 0, "fault": None, "instance": "microwave-0007",
        "category": "microwave", "split": "test", "perception": "learned",
        "settings": "3f2a9c0d1b7e4a55",
    }
    line = json.dumps(row, separators=(",", ":"))
    write("results_jsonl", "two-rows.jsonl", line + "\n" + line.replace('"seed":3', '"seed":4') + "\n")
    write("results_jsonl", "missing-newline.jsonl", line)
    write("results_jsonl", "torn.jsonl", line + "\n" + line[:40])
    write("results_jsonl", "small.jsonl", '{"a":1}\n{"a":2}\n{"a"')


if __name__ == "__main__":
    weights_seeds()
    weights_regressions()
    urdf_seeds()
    mjcf_seeds()
    scene_seeds()
    results_seeds()
    for d in sorted(SEEDS.iterdir()):
        print(d.name, len(list(d.iterdir())), "files")
