"""dm_control compatibility of the project's generated objects.

Every ``*.xml`` file in the folder named by ``FLOWBOT_MJCF_DIR`` (standalone MJCF written by
``ObjectModel::to_mjcf``) is one test case: ``dm_control.mjcf`` parses it, it attaches to an arena
with a floor, the arena compiles, a few hundred physics steps keep the state finite, and the
object's joints are present in the attached model under the attachment's namespace.

Run by ``tests/tests/dm_control.rs`` (``cargo test -p flowbot-tests --test dm_control``); by hand:
``FLOWBOT_MJCF_DIR=some/dir .venv/bin/python -m pytest -q tests/python/test_dm_control.py``.
"""

import os
import pathlib

# dm_control.mjcf needs no OpenGL; keep it from probing for a display.
os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dm_control import mjcf  # noqa: E402

ENV = "FLOWBOT_MJCF_DIR"
STEPS = 500
FREE = 0  # mjJNT_FREE


def _mjcf_dir():
    value = os.environ.get(ENV)
    return pathlib.Path(value) if value else None


def _mjcf_files():
    folder = _mjcf_dir()
    if folder is None or not folder.is_dir():
        return []
    return sorted(folder.glob("*.xml"))


FILES = _mjcf_files()


def test_mjcf_dir_holds_models():
    folder = _mjcf_dir()
    assert folder is not None, f"set {ENV} to a folder of standalone MJCF files (*.xml)"
    assert folder.is_dir(), f"{ENV}={folder} is not a folder"
    assert FILES, f"{ENV}={folder} holds no *.xml file"


def _arena():
    arena = mjcf.RootElement(model="arena")
    arena.worldbody.add(
        "geom", name="floor", type="plane", size=[5, 5, 0.1], rgba=[0.5, 0.5, 0.5, 1]
    )
    arena.worldbody.add("light", name="sun", pos=[0, 0, 3], dir=[0, 0, -1])
    return arena


def _assert_finite(physics, what):
    data = physics.data
    for field in ("qpos", "qvel", "qacc", "xpos", "xquat"):
        value = np.asarray(getattr(data, field))
        assert np.all(np.isfinite(value)), f"{what}: non-finite {field} at t={data.time:.3f} s"


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_object_parses_attaches_and_simulates(path):
    model = mjcf.from_path(str(path))
    joints = [j for j in model.find_all("joint") if j.tag in ("joint", "freejoint")]
    assert joints, f"{path.name}: an articulated object without joints"
    names = [j.name for j in joints]
    assert all(names), f"{path.name}: unnamed joint(s): {names}"

    # The object alone compiles too (what MuJoCo's `simulate` would load); its compiled joint
    # types (defaults classes applied) are what the attached copy must have.
    alone = mjcf.Physics.from_mjcf_model(model)
    types = {n: int(alone.model.jnt_type[alone.model.name2id(n, "joint")]) for n in names}

    # A free-standing base: MuJoCo allows a free joint only on a top-level body, and an attached
    # model's bodies hang below the attachment frame, so (as dm_control's composer does for free
    # entities) the free joint moves from the object's root body to the attachment frame.
    free = [j for j in joints if types[j.name] == FREE]
    for j in free:
        assert j.parent.parent.tag == "worldbody", (
            f"{path.name}: free joint {j.name!r} is not on a top-level body"
        )
        j.remove()
    names = [n for n in names if types[n] != FREE]

    arena = _arena()
    attachment_frame = arena.attach(model)
    assert attachment_frame is not None
    if free:
        attachment_frame.add("freejoint")
    namespace = model.model
    assert namespace, f"{path.name}: the model has no name, so no namespace"

    physics = mjcf.Physics.from_mjcf_model(arena)
    for name in names:
        full = f"{namespace}/{name}"
        element = arena.find("joint", full)
        assert element is not None, f"{path.name}: joint {full!r} not found in the arena"
        assert element.full_identifier == full
        jnt_id = physics.model.name2id(full, "joint")
        jnt_type = int(physics.model.jnt_type[jnt_id])
        assert jnt_type == types[name], (
            f"{path.name}: joint {full!r} has type {jnt_type}, alone {types[name]}"
        )
    n_free = int(np.sum(physics.model.jnt_type == FREE))
    assert n_free == len(free), f"{path.name}: {n_free} free joints, expected {len(free)}"
    assert physics.model.njnt == len(names) + len(free), (
        f"{path.name}: the arena has {physics.model.njnt} joints, "
        f"the object {len(names) + len(free)}"
    )

    physics.forward()
    _assert_finite(physics, f"{path.name} at start")
    for _ in range(STEPS):
        physics.step()  # raises PhysicsError on MuJoCo's divergence warnings
    _assert_finite(physics, f"{path.name} after {STEPS} steps")
    assert physics.data.time > 0.0
