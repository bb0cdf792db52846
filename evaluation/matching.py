"""Corner matching now lives in the dataset contract (dataset_contract.matching), because
the LocNet trainer needs it too and training must not import evaluation internals; this
module keeps the old import path for the evaluator and for users."""

from dataset_contract.matching import (  # noqa: F401
    greedy_rank_flags,
    greedy_score_matching,
    match_one_to_one,
    pairwise_distances,
)

__all__ = ["greedy_rank_flags", "greedy_score_matching", "match_one_to_one", "pairwise_distances"]
