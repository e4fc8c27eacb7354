"""Baselines: optimisers that stand on no MORE module (CMA-ES, lq-CMA-ES, BOBYQA, NGOpt,
random search and the policy-search methods of the field).

Each is one ask/tell class (or factory) behind the contract of :mod:`more`; they share
only the neutral helpers :mod:`more._validate` and :mod:`more.sampling`.
"""
