"""Evaluation of towel-corner detectors: matching, metrics, tables, plots and overlays.

The entry points other packages use::

    from evaluation import CornerEvaluator, evaluate_predictions
    results = evaluate_predictions(samples, predictions, eval_size=(768, 768))
    results["metrics"]["f1@20px"]

Tables (:mod:`evaluation.tables`) and plots (:mod:`evaluation.plots`) are rendered only
from such results dicts. See docs/evaluation.md for every metric's definition.
"""

from evaluation.evaluator import CornerEvaluator, evaluate_predictions, flatten_results

__all__ = ["CornerEvaluator", "evaluate_predictions", "flatten_results"]
