"""A plug-in whose name is not an AlgorithmSpec."""

NotASpec = {"name": "not_a_spec"}
