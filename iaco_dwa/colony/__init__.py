"""The ant colony behind :mod:`iaco_dwa.aco`, in parts: ``params`` (:class:`ACOParams`), ``equations``
(Eqs 1-8), ``walk`` (the ant walk and the local search, numpy and numba) and ``run`` (one colony run).
Import from :mod:`iaco_dwa.aco`, which documents the readings of the paper and plans with the colony.
"""
