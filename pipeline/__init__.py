"""Code that spans every stage: the CPU demo, the paper-table reproductions and the shift suite.

The stages (simgen, training, evaluation) meet only in dataset_contract; whatever needs
two of them at once (train, then score with the evaluator) lives here, above them.
"""
