"""The embodiment registry against the paper's Table I, cell by cell, and registry extension by YAML."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from human2locoman.embodiments import default_registry, get_embodiment, load_embodiments
from human2locoman.errors import ConfigError

COLUMNS = (
    "head_images",
    "wrist_image",
    "body_proprio",
    "r_eef_proprio",
    "l_eef_proprio",
    "body_pose",
    "r_eef_pose",
    "l_eef_pose",
    "r_grasp_action",
    "l_grasp_action",
)
# Table I of the paper (1 = check mark, 0 = cross), row by row.
TABLE_I = {
    "human_unimanual_right": (1, 0, 1, 1, 0, 1, 1, 0, 1, 0),
    "human_unimanual_left": (1, 0, 1, 0, 1, 1, 0, 1, 0, 1),
    "human_bimanual": (1, 0, 1, 1, 1, 1, 1, 1, 1, 1),
    "locoman_unimanual_right": (1, 1, 1, 1, 1, 1, 1, 0, 1, 0),
    "locoman_unimanual_left": (1, 1, 1, 1, 1, 1, 0, 1, 0, 1),
    "locoman_bimanual": (1, 0, 1, 1, 1, 0, 1, 1, 1, 1),
}
CELLS = [(name, column, bool(row[i])) for name, row in TABLE_I.items() for i, column in enumerate(COLUMNS)]
RIGHT, LEFT = slice(0, 6), slice(6, 12)


def table_cell(name: str, column: str) -> bool:
    """Read one cell of Table I off the registry entry; a pose cell needs its whole 6-value block."""
    e = get_embodiment(name)
    p, a = e.proprio_masks, e.action_masks
    cells = {
        "head_images": e.has_image("main"),
        "wrist_image": e.has_image("wrist"),
        "body_proprio": bool(p["body"].all()),
        "r_eef_proprio": bool(p["eef"][RIGHT].all() and p["eef_to_body"][RIGHT].all()),
        "l_eef_proprio": bool(p["eef"][LEFT].all() and p["eef_to_body"][LEFT].all()),
        "body_pose": bool(a["body"].any()),
        "r_eef_pose": bool(a["eef"][RIGHT].all()),
        "l_eef_pose": bool(a["eef"][LEFT].all()),
        "r_grasp_action": bool(a["gripper"][0]),
        "l_grasp_action": bool(a["gripper"][1]),
    }
    return cells[column]


@pytest.mark.parametrize(("name", "column", "expected"), CELLS, ids=[f"{n}-{c}" for n, c, _ in CELLS])
def test_table_one_cell(name: str, column: str, expected: bool) -> None:
    assert table_cell(name, column) == expected


def test_registry_has_exactly_the_table_rows() -> None:
    registry = default_registry()
    assert sorted(registry.names()) == sorted(TABLE_I)
    for name in TABLE_I:
        body, _, rest = name.partition("_")
        mode = rest.replace("unimanual_", "unimanual-")
        e = registry[name]
        assert (e.body, e.mode) == (body, mode)
        assert registry.find(body, mode) is e


def test_masks_are_all_or_nothing_per_block_except_robot_torso() -> None:
    for name in TABLE_I:
        e = get_embodiment(name)
        for masks in (e.proprio_masks, e.action_masks):
            for modality in ("eef", "eef_to_body"):
                if modality in masks:
                    for block in (masks[modality][RIGHT], masks[modality][LEFT]):
                        assert block.all() or not block.any()
        # Proprioceptive gripper entries follow the arms whose end effectors are observed.
        np.testing.assert_array_equal(
            e.proprio_masks["gripper"], [table_cell(name, "r_eef_proprio"), table_cell(name, "l_eef_proprio")]
        )
    robot_uni = get_embodiment("locoman_unimanual_right").action_masks["body"]
    np.testing.assert_array_equal(robot_uni, [False, False, False, True, True, True])
    assert not get_embodiment("locoman_bimanual").action_masks["body"].any()
    assert get_embodiment("human_bimanual").action_masks["body"].all()


@pytest.mark.parametrize(
    ("name", "wrist"),
    [
        ("locoman_unimanual_right", [True, False]),
        ("locoman_unimanual_left", [False, True]),
        ("locoman_bimanual", [False, False]),
        ("human_bimanual", [False, False]),
    ],
)
def test_schema_masks(name: str, wrist: list[bool]) -> None:
    masks = get_embodiment(name).schema_masks()
    assert {k: v.shape for k, v in masks.items()} == {
        "img_main": (1,),
        "img_wrist": (2,),
        "proprio_body": (6,),
        "proprio_eef": (12,),
        "proprio_gripper": (2,),
        "act_body": (6,),
        "act_eef": (12,),
        "act_gripper": (2,),
    }
    assert all(v.dtype == bool for v in masks.values())
    np.testing.assert_array_equal(masks["img_wrist"], wrist)
    np.logical_not(masks["act_eef"], out=masks["act_eef"])  # callers own their copy
    assert not np.array_equal(get_embodiment(name).schema_masks()["act_eef"], masks["act_eef"])


def test_masks_are_read_only_and_description_is_json() -> None:
    e = get_embodiment("human_unimanual_left")
    with pytest.raises(ValueError, match="read-only"):
        e.action_masks["eef"][0] = True
    described = json.loads(json.dumps(e.to_dict()))
    assert described["images"] == ["main"]
    assert described["action_masks"]["eef"] == [0] * 6 + [1] * 6


def test_unknown_embodiment_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown embodiment 'spot'"):
        default_registry()["spot"]
    with pytest.raises(ConfigError, match="no embodiment for body 'human' in mode 'sideways'"):
        default_registry().find("human", "sideways")


def test_extra_yaml_adds_and_overrides_embodiments(tmp_path: Path) -> None:
    extra = tmp_path / "more.yaml"
    extra.write_text(
        "embodiments:\n"
        "  locoman_unimanual_right_blind:\n"
        "    body: locoman\n"
        "    mode: unimanual-right\n"
        "    images: []\n"
        "    proprio: {body: [body.xyz], eef: [right]}\n"
        "    actions: {eef: [right], gripper: [right]}\n"
        "  human_bimanual:\n"
        "    body: human\n"
        "    mode: bimanual\n"
        "    images: [main]\n"
        "    actions: {eef: [right, left]}\n"
    )
    registry = load_embodiments(extra)
    assert len(registry.names()) == len(TABLE_I) + 1
    blind = registry["locoman_unimanual_right_blind"]
    assert blind.images == ()
    np.testing.assert_array_equal(blind.proprio_masks["body"], [True, True, True, False, False, False])
    assert not blind.proprio_used("gripper") and not blind.action_used("body")
    assert not registry["human_bimanual"].action_used("gripper")
    assert default_registry()["human_bimanual"].action_used("gripper")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("embodiments: [unclosed", "not valid YAML"),
        ("- just a list", "expected a mapping"),
        ("embodiments:\n  x: {body: robot, mode: bimanual}\n", "body must be 'human' or 'locoman'"),
        ("embodiments:\n  x: {body: human, mode: upside-down}\n", "mode must be"),
        ("embodiments:\n  x: {body: human, mode: bimanual, colour: red}\n", "unknown key"),
        ("embodiments:\n  x: {body: human, mode: bimanual, images: [thermal]}\n", "unknown image view 'thermal'"),
        ("embodiments:\n  x: {body: human, mode: bimanual, proprio: {eef: [right.quat]}}\n", "bad selector"),
        ("embodiments:\n  x: {body: human, mode: bimanual, actions: {torque: [right]}}\n", "unknown modality 'torque'"),
        ("embodiments:\n  x: {body: human, mode: bimanual, actions: {eef: [middle]}}\n", "no block 'middle'"),
    ],
)
def test_bad_yaml_is_a_config_error(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_embodiments(path)


def test_missing_extra_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="embodiment file not found"):
        load_embodiments(tmp_path / "absent.yaml")
