"""Running and evaluating trees: single episodes, the paper's protocol, results tables."""
