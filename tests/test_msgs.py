"""ema_msgs: the .msg/.srv files, the rclpy types rosidl built from them, and the
Rust registry (type hashes, schemas, standard definitions) must all agree.

Needs the venv of scripts/setup.sh (ema_msgs built into it) and cargo.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "ema_msgs"
SHARE = Path(sys.prefix) / "share"
REGISTRY_DEFS = PKG / "src" / "registry" / "defs"

# .msg primitive -> the spelling of rclpy's get_fields_and_field_types()
RCLPY_PRIMITIVES = {
    "bool": "boolean", "byte": "octet", "char": "uint8", "float32": "float", "float64": "double",
    "int8": "int8", "uint8": "uint8", "int16": "int16", "uint16": "uint16", "int32": "int32",
    "uint32": "uint32", "int64": "int64", "uint64": "uint64", "string": "string", "wstring": "wstring",
}


def parse_msg(text: str, package: str) -> tuple[list[tuple[str, str]], dict[str, tuple[str, str]]]:
    """Fields [(name, type as written)] and constants {name: (type, value)} of a .msg text."""
    fields, constants = [], {}
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        typ, rest = line.split(None, 1)
        if "=" in rest:
            name, value = rest.split("=", 1)
            constants[name.strip()] = (typ, value.strip())
        else:
            fields.append((rest.split()[0], typ))
    return fields, constants


def rclpy_spelling(typ: str, package: str) -> str:
    """`ema_msgs/MonitorState[]` -> `sequence<ema_msgs/MonitorState>`, `float64` -> `double`."""
    match = re.fullmatch(r"([A-Za-z0-9_/]+)(\[(<=)?(\d*)\])?", typ)
    assert match, typ
    base, array, bounded, size = match.groups()
    base = RCLPY_PRIMITIVES.get(base, base if "/" in base else f"{package}/{base}")
    if array is None:
        return base
    if bounded:
        return f"sequence<{base}, {size}>"
    return f"sequence<{base}>" if not size else f"{base}[{size}]"


def split_srv(text: str) -> tuple[str, str]:
    request, response = re.split(r"^---\s*$", text, maxsplit=1, flags=re.M)
    return request, response


def ema_types():
    """(python class, definition text) for every ema_msgs message and service half."""
    import ema_msgs.msg
    import ema_msgs.srv

    out = []
    for path in sorted((PKG / "msg").glob("*.msg")):
        out.append((getattr(ema_msgs.msg, path.stem), path.read_text()))
    for path in sorted((PKG / "srv").glob("*.srv")):
        srv = getattr(ema_msgs.srv, path.stem)
        request, response = split_srv(path.read_text())
        out.extend([(srv.Request, request), (srv.Response, response)])
    return out


def rosidl_hashes() -> dict[str, str]:
    """Every type hash in the venv's rosidl-generated JSON (standard wheels and ema_msgs)."""
    hashes = {}
    for path in SHARE.glob("*/*/*.json"):
        if path.parent.name not in ("msg", "srv", "action"):
            continue
        try:
            data = json.loads(path.read_text())
        except (ValueError, UnicodeDecodeError):
            continue
        for entry in data.get("type_hashes", []):
            hashes[entry["type_name"]] = entry["hash_string"]
    return hashes


@pytest.fixture(scope="module")
def rust_registry():
    """The Rust side: {name: hash} and {name: schema} from the type_hashes example."""
    def run(*extra):
        cmd = ["cargo", "run", "--release", "--quiet", "-p", "ema_msgs", "--example", "type_hashes", "--", *extra]
        result = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
        if result.returncode != 0:
            pytest.fail(f"{' '.join(cmd)} failed:\n{result.stderr[-3000:]}", pytrace=False)
        return json.loads(result.stdout)
    return {"hashes": run(), "schemas": run("--schemas")}


def test_ema_msgs_is_built_into_the_venv():
    for kind, ext in (("msg", "msg"), ("srv", "srv")):
        for path in (PKG / kind).glob(f"*.{ext}"):
            installed = SHARE / "ema_msgs" / kind / path.name
            assert installed.is_file(), f"{installed} missing: run scripts/setup.sh"
            assert installed.read_text() == path.read_text(), \
                f"{installed} is stale: run scripts/setup.sh"


@pytest.mark.parametrize("index", range(5))
def test_rclpy_fields_match_definition_files(index):
    types = ema_types()
    assert len(types) == 5, [t.__name__ for t, _ in types]
    cls, text = types[index]
    fields, constants = parse_msg(text, "ema_msgs")
    expected = {name: rclpy_spelling(typ, "ema_msgs") for name, typ in fields}
    actual = cls.get_fields_and_field_types()
    assert list(actual.items()) == list(expected.items()), cls.__name__
    for name, (_typ, value) in constants.items():
        assert getattr(cls, name) == int(value), f"{cls.__name__}.{name}"


def test_inject_fault_constants():
    from ema_msgs.srv import InjectFault
    assert (InjectFault.Request.HARDOVER, InjectFault.Request.HARDOVER_RANDOM) == (0, 1)


def test_rust_hashes_equal_rosidl_hashes(rust_registry):
    reference = rosidl_hashes()
    rust = rust_registry["hashes"]
    for must in ("ema_msgs/msg/MotorCurrents", "ema_msgs/msg/MonitorFlags", "ema_msgs/srv/InjectFault",
                 "sensor_msgs/msg/JointState", "std_srvs/srv/Trigger"):
        assert must in rust, f"Rust registry lacks {must}"
    missing = sorted(set(rust) - set(reference))
    assert not missing, f"no rosidl hash in {SHARE} for {missing}"
    wrong = {name: (h, reference[name]) for name, h in rust.items() if reference[name] != h}
    assert not wrong, f"Rust hash != rosidl hash (rust, rosidl): {wrong}"


def test_standard_definitions_are_the_installed_ones():
    files = sorted(p for p in REGISTRY_DEFS.rglob("*") if p.suffix in (".msg", ".srv"))
    assert len(files) >= 10
    for path in files:
        installed = SHARE / path.relative_to(REGISTRY_DEFS)
        assert installed.is_file(), f"no {installed}"
        assert path.read_bytes() == installed.read_bytes(), f"{path} differs from {installed}"


def test_schemas_alone_decode_to_the_right_types(rust_registry):
    """Each ros2msg schema, given to rosbags' parser with no other knowledge, must
    yield types whose RIHS01 hash is rosidl's: the schema is complete and exact.

    rosbags hashes a .msg `char` differently from rosidl (which maps it to uint8),
    so for the one type with a `char` field (ServiceEventInfo) the expected value
    is rosbags' own hash of its built-in Jazzy definition instead."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    reference = rosidl_hashes()
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    checked = 0
    for name, schema in rust_registry["schemas"].items():
        if "/srv/" in name:
            assert schema.startswith("=" * 80 + f"\nSRV: {name}\n")
            continue
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(schema, name))
        uses_char = re.search(r"^char\b", schema, flags=re.M) is not None
        expected = jazzy.hash_rihs01(name) if uses_char else reference[name]
        assert store.hash_rihs01(name) == expected, name
        checked += 1
    assert checked >= 13


def test_rosbags_agrees_with_rosidl_on_ema_msgs():
    """Cross-check: rosbags' own parse of the .msg files hashes like rosidl."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    reference = rosidl_hashes()
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in (PKG / "msg").glob("*.msg"):
        types.update(get_types_from_msg(path.read_text(), f"ema_msgs/msg/{path.stem}"))
    store.register(types)
    for path in (PKG / "msg").glob("*.msg"):
        name = f"ema_msgs/msg/{path.stem}"
        assert store.hash_rihs01(name) == reference[name], name
