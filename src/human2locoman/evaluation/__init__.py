"""Evaluation: closed-loop rollouts of checkpoints on tasks, metrics, reports (``h2l eval``).

From code::

    from human2locoman.evaluation.evaluate import EvalConfig, evaluate
    from human2locoman.evaluation.report import write_report
    from human2locoman.evaluation.rollout import RolloutConfig

    config = EvalConfig({"scratch": Path(...), "pretrained": Path(...)}, out=Path("eval"),
                        rollout=RolloutConfig(task="toy_collection", mode="unimanual-right"), workers=2)
    result = evaluate(config)  # EvalResult: per checkpoint, metrics["id" | "ood"] and every rollout
    write_report(result, config.out)  # eval.json, summary.md, substeps.png (videos are already in out/videos)

Modules: ``rollout`` (one rollout, seeds, records), ``metrics`` (SR, TS, per-substep success),
``evaluate`` (jobs, process pool, validation loss), ``report`` (files), ``cli``.
"""
