"""Datasets: where houses and episodes come from, below both the evaluation and the env adapters.

* :mod:`~semnav.datasets.procthor`: ProcTHOR houses (files, asset sizes, AI2's ``prior`` ProcTHOR-10k);
* :mod:`~semnav.datasets.semmap`: SemExp / PONI top-down semantic maps and their episodes;
* :mod:`~semnav.datasets.habitat`: our episodes as a habitat ObjectNav-v1 dataset and back, and the
  world frame <-> habitat's (no habitat import);
* :mod:`~semnav.datasets.sources`: the house source named on the command line, with its identity.

This package imports :mod:`semnav.sim` (houses, occupancy, episodes) and the core modules, never
:mod:`semnav.eval` nor :mod:`semnav.envs` (``tests/unit/test_layering.py``).
"""
