"""Our episodes as habitat ObjectNav-v1 datasets, and back; our world frame <-> habitat's. No habitat import.

* :mod:`~semnav.datasets.habitat.objectnav`: export (scene files, episodes, a habitat config) and import;
* :mod:`~semnav.datasets.habitat.frames`: positions and headings between our frame and habitat's.

The habitat-lab adapters that use them live in :mod:`semnav.envs.habitat`.
"""
