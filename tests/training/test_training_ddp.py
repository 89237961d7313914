"""DDP on two CPU processes (gloo) ends with the same parameters as one process on the same global batch."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp
from h2l_train_helpers import ddp_worker, make_dataset, tiny_config

from human2locoman.training import checkpoint as ckpt
from human2locoman.training.trainer import Trainer


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_two_cpu_processes_match_one_process(tmp_path: Path) -> None:
    data = make_dataset(tmp_path, "locoman_unimanual_right", episodes=3, length=10)
    config = tiny_config(steps=5, batch_size=4, trunk_dropout=0.0, eval_every=5, checkpoint_every=5)
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        single = Trainer(config, [data], tmp_path / "single", progress=False).fit()
    finally:
        torch.set_num_threads(previous)
    args = (2, _free_port(), config.to_dict(), [str(data)], str(tmp_path / "ddp"))
    mp.spawn(ddp_worker, args=args, nprocs=2, join=True)

    one = ckpt.read_tensors(tmp_path / "single" / "checkpoints" / "last")
    two = ckpt.read_tensors(tmp_path / "ddp" / "checkpoints" / "last")
    assert one.keys() == two.keys()
    assert single.losses[-1] < single.losses[0]  # the parameters did move
    for key in one:
        torch.testing.assert_close(two[key], one[key], rtol=1e-5, atol=1e-6)
    meta = ckpt.read_meta(tmp_path / "ddp" / "checkpoints" / "last")
    assert meta.step == 5 and len(meta.rng_states) == 2
    assert meta.val_loss == pytest.approx(single.val_losses[5], rel=1e-5)
