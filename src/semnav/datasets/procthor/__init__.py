"""ProcTHOR houses (AI2's Unity layouts) as :class:`~semnav.sim.house.House` values.

Modules, lowest first:

* :mod:`~semnav.datasets.procthor.categories`: ProcTHOR room types and objectTypes as ours;
* :mod:`~semnav.datasets.procthor.assets`: asset sizes (the reduced table or ``asset-database.json``);
* :mod:`~semnav.datasets.procthor.convert`: one house JSON -> a validated house (the frame rules);
* :mod:`~semnav.datasets.procthor.load`: house files (``.jsonl.gz``, ...) with what was skipped;
* :mod:`~semnav.datasets.procthor.prior`: AI2's ``procthor`` asset database and ``prior``'s ProcTHOR-10k;
* :mod:`~semnav.datasets.procthor.rooms`: which rooms of a house open into which.
"""
