"""How far a run can be trusted: exact references, error measures, convergence orders
and the stability classification."""
